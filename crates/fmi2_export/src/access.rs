//! What every `fmi2Get*` and `fmi2Set*` checks per value, decided once when an instance is
//! created instead of on every value: for each value reference the variable's kind, storage
//! index, the calling states in which it may be set and, for a Real, the interval of acceptable
//! values.
//!
//! The table is only a shortcut. The rules themselves are [`settable_in`] (which states allow
//! a set) and `check_real` / `check_integer` in `instance.rs` (which values are acceptable): the
//! table is computed from them, and any value the table does not accept at once is checked
//! again by them, which also builds the error message. So a call that passes the table would
//! have passed the rules, and a call that fails gets exactly the rules' error (tested for every
//! variable in every state below).

use fmu_model::{Causality, Initial, ModelInfo, VarKind, Variability, VariableInfo};

use crate::calling_state::{CallingState, StateSet};

/// May `v` be set in `state`? (FMI 2.0, section 4.2.4, table of fmi2SetXXX; section 3.2.3 for
/// Model Exchange.) Inputs may also be set in Instantiated, as the Reference FMUs allow, so
/// that importers which apply every start value before initialization work.
pub fn settable_in(state: CallingState, v: &VariableInfo) -> bool {
    match state {
        CallingState::Instantiated => {
            v.causality == Causality::Input
                || (v.variability != Variability::Constant
                    && matches!(v.initial, Initial::Exact | Initial::Approx))
        }
        CallingState::InitializationMode => {
            v.causality == Causality::Input
                || (v.variability != Variability::Constant && v.initial == Initial::Exact)
        }
        CallingState::StepComplete | CallingState::EventMode => {
            v.causality == Causality::Input
                || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        // Model Exchange, section 3.2.3: only continuous-time inputs while integrating.
        CallingState::ContinuousTimeMode => {
            v.causality == Causality::Input && v.variability == Variability::Continuous
        }
        _ => false,
    }
}

/// A set of variable kinds (the kinds one getter or setter accepts).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Kinds(u8);

impl Kinds {
    pub const fn of(kinds: &[VarKind]) -> Kinds {
        let mut bits = 0;
        let mut i = 0;
        while i < kinds.len() {
            bits |= 1 << kinds[i] as u8;
            i += 1;
        }
        Kinds(bits)
    }

    #[inline]
    fn contains(self, kind: VarKind) -> bool {
        self.0 & (1 << kind as u8) != 0
    }
}

/// The facts of one variable that a get or set needs.
#[derive(Debug, Clone, Copy)]
pub struct Access {
    pub info: &'static VariableInfo,
    pub kind: VarKind,
    /// Position in the model's array of this kind.
    pub index: usize,
    /// `fmi2SetReal` writes it through `Model::write_input_or_state`.
    pub input: bool,
    /// A derivative variable computed on demand (`VariableInfo::computed_derivative`).
    pub derivative: bool,
    /// The calling states in which it may be set.
    settable: StateSet,
    /// A Real is acceptable iff `lo <= x <= hi`: its min and max, clipped to the finite
    /// numbers, so that NaN and the infinities fail the same two comparisons.
    lo: f64,
    hi: f64,
}

impl Access {
    fn new(v: &'static VariableInfo) -> Access {
        Access {
            info: v,
            kind: v.kind,
            index: v.index,
            input: v.causality == Causality::Input,
            derivative: v.computed_derivative,
            settable: StateSet::all_where(|s| settable_in(s, v)),
            lo: v.min.unwrap_or(f64::MIN).max(f64::MIN),
            hi: v.max.unwrap_or(f64::MAX).min(f64::MAX),
        }
    }

    #[inline]
    pub fn settable_in(&self, state: CallingState) -> bool {
        self.settable.contains(state)
    }

    /// Is the Real `x` finite and within min and max?
    #[inline]
    pub fn accepts_real(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }
}

/// The [`Access`] of every value reference of one model, indexed by value reference.
#[derive(Debug)]
pub struct AccessTable(Box<[Option<Access>]>);

impl AccessTable {
    pub fn new(info: &'static ModelInfo) -> AccessTable {
        let entries = (0..info.vr_index.len())
            .map(|vr| info.variable(vr as u32).map(Access::new))
            .collect();
        AccessTable(entries)
    }

    /// The variable of `vr` if it is one of `kinds` (None: unknown, or of another kind).
    #[inline]
    pub fn get(&self, vr: u32, kinds: Kinds) -> Option<&Access> {
        match self.0.get(vr as usize) {
            Some(Some(a)) if kinds.contains(a.kind) => Some(a),
            _ => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_model::Start;

    #[test]
    fn kinds_hold_exactly_their_members() {
        let k = Kinds::of(&[VarKind::Integer, VarKind::Enumeration]);
        assert!(k.contains(VarKind::Integer) && k.contains(VarKind::Enumeration));
        assert!(!k.contains(VarKind::Real) && !k.contains(VarKind::Boolean));
    }

    const fn variable(
        vr: u32,
        kind: VarKind,
        causality: Causality,
        variability: Variability,
        initial: Initial,
        min: Option<f64>,
        max: Option<f64>,
    ) -> VariableInfo {
        VariableInfo {
            name: "v",
            vr,
            kind,
            index: vr as usize,
            causality,
            variability,
            initial,
            start: Start::None,
            min,
            max,
            unit: None,
            enum_items: &[],
            computed_derivative: false,
        }
    }

    use Causality as C;
    use Initial as I;
    use VarKind as K;
    use Variability as V;

    /// One variable of each causality, variability and initial the models use, with and
    /// without bounds (value references 1..=9; 0 and 10 are unknown).
    static VARIABLES: [VariableInfo; 9] = [
        variable(
            1,
            K::Real,
            C::Input,
            V::Continuous,
            I::None,
            Some(-24.0),
            Some(24.0),
        ),
        variable(
            2,
            K::Real,
            C::Output,
            V::Continuous,
            I::Calculated,
            None,
            None,
        ),
        variable(
            3,
            K::Real,
            C::Parameter,
            V::Tunable,
            I::Exact,
            Some(0.0),
            None,
        ),
        variable(
            4,
            K::Real,
            C::Parameter,
            V::Fixed,
            I::Exact,
            None,
            Some(1e3),
        ),
        variable(5, K::Real, C::Local, V::Continuous, I::Approx, None, None),
        variable(6, K::Real, C::Local, V::Constant, I::Exact, None, None),
        variable(
            7,
            K::Integer,
            C::Parameter,
            V::Fixed,
            I::Exact,
            Some(0.0),
            Some(2.0),
        ),
        variable(
            8,
            K::Enumeration,
            C::Parameter,
            V::Fixed,
            I::Exact,
            None,
            None,
        ),
        VariableInfo {
            computed_derivative: true,
            ..variable(
                9,
                K::Real,
                C::Local,
                V::Continuous,
                I::Calculated,
                None,
                None,
            )
        },
    ];
    const NONE: u16 = u16::MAX;
    static VR_INDEX: [u16; 11] = [NONE, 0, 1, 2, 3, 4, 5, 6, 7, 8, NONE];
    static INFO: ModelInfo = ModelInfo {
        model_identifier: "access_test",
        model_name: "access_test",
        guid: "",
        variables: &VARIABLES,
        vr_index: &VR_INDEX,
        n_real: 7,
        n_integer: 2,
        n_boolean: 0,
        log_categories: &[],
        states: &[],
        model_exchange: true,
        provides_directional_derivative: false,
        arrays: &[],
    };

    /// The table says what the rules say, for every variable and state, and for Reals at the
    /// bounds, just beyond them, NaN, the infinities and the extremes (the acceptance written
    /// out here as FMI states it: finite, not below min, not above max).
    #[test]
    fn the_table_agrees_with_the_rules() {
        let table = AccessTable::new(&INFO);
        let all = Kinds::of(&[K::Real, K::Integer, K::Boolean, K::Enumeration]);
        for vr in [0, 10, 11, u32::MAX] {
            assert!(table.get(vr, all).is_none(), "vr {vr}");
        }
        for v in &VARIABLES {
            let a = table.get(v.vr, Kinds::of(&[v.kind])).expect("known vr");
            assert!(std::ptr::eq(a.info, v));
            assert_eq!((a.kind, a.index), (v.kind, v.index));
            assert_eq!(a.derivative, v.vr == 9);
            assert_eq!(a.input, v.vr == 1);
            for k in [K::Real, K::Integer, K::Boolean, K::Enumeration] {
                assert_eq!(table.get(v.vr, Kinds::of(&[k])).is_some(), k == v.kind);
            }
            for state in CallingState::ALL {
                assert_eq!(
                    a.settable_in(state),
                    settable_in(state, v),
                    "{} {state:?}",
                    v.vr
                );
            }
            let mut values = vec![
                0.0,
                -0.0,
                1.0,
                -1.0,
                f64::NAN,
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::MAX,
                f64::MIN,
                f64::MIN_POSITIVE,
            ];
            for bound in [v.min, v.max].into_iter().flatten() {
                values.extend([bound, bound.next_up(), bound.next_down()]);
            }
            for x in values {
                let rule =
                    x.is_finite() && v.min.is_none_or(|m| x >= m) && v.max.is_none_or(|m| x <= m);
                assert_eq!(a.accepts_real(x), rule, "vr {} = {x}", v.vr);
            }
        }
    }

    /// The states a set is allowed in, for the variables above, as the standard's table says.
    #[test]
    fn settable_follows_the_standard() {
        use CallingState::*;
        let states = |vr: u32| -> Vec<CallingState> {
            let v = INFO.variable(vr).unwrap();
            CallingState::ALL
                .into_iter()
                .filter(|&s| settable_in(s, v))
                .collect()
        };
        let input = [
            Instantiated,
            InitializationMode,
            StepComplete,
            EventMode,
            ContinuousTimeMode,
        ];
        assert_eq!(states(1), input);
        assert_eq!(states(2), []);
        assert_eq!(
            states(3),
            [Instantiated, InitializationMode, StepComplete, EventMode]
        );
        assert_eq!(states(4), [Instantiated, InitializationMode]);
        assert_eq!(states(5), [Instantiated]);
        assert_eq!(states(6), []);
    }
}
