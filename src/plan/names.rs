//! The names of the plan's choices, one table per enum, canonical name first (the way
//! [`crate::transform::TRANSFORMS`] keeps the transforms' names): the checker parses with
//! `parse`, lists `NAMES` in its "unknown choice" messages, and plans, reports and messages
//! print `name`.

use super::{
    CommandMode, DesignKind, ImputeMethod, ModelKind, OptimizerKind, Profile, Target, VarType,
};

macro_rules! names {
    ($($t:ident { $($v:ident => [$($n:literal),+]),+ $(,)? })+) => {$(
        impl $t {
            /// Every value with the names it is known by, canonical name first.
            pub const NAMES: &'static [($t, &'static [&'static str])] = &[$(($t::$v, &[$($n),+])),+];

            /// Looks a value up by any of its names.
            pub fn parse(s: &str) -> Option<$t> {
                Self::NAMES.iter().find(|(_, ns)| ns.contains(&s)).map(|(v, _)| *v)
            }

            /// The canonical name, as specs write it and plans show it.
            pub fn name(self) -> &'static str {
                Self::NAMES.iter().find(|(v, _)| *v == self).map_or("", |(_, ns)| ns[0])
            }

            /// The canonical names, in table order, for error messages.
            pub fn canonical_names() -> Vec<&'static str> {
                Self::NAMES.iter().map(|(_, ns)| ns[0]).collect()
            }
        }
    )+};
}

names! {
    CommandMode { Worker => ["worker"], PerEval => ["per-eval", "per_eval"] }
    VarType { Integer => ["integer"], Numeric => ["numeric"], Factor => ["factor"] }
    Profile { Spot => ["spot"], Default => ["default"] }
    DesignKind { Lhd => ["lhd"], Uniform => ["uniform"] }
    ModelKind { Kriging => ["kriging"], Gp => ["gp"] }
    Target { Y => ["y"], S => ["s"], Ei => ["ei"] }
    OptimizerKind { Lhd => ["lhd"], De => ["de"] }
    ImputeMethod { Max => ["max"], Mean => ["mean"] }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The canonical names are what the plan's JSON writes, so a spec, a plan file and a
    /// message all spell a choice alike.
    #[test]
    fn canonical_names_round_trip_and_match_serde() {
        fn check<T: Copy + PartialEq + std::fmt::Debug + serde::Serialize>(
            names: &[(T, &[&str])],
            parse: fn(&str) -> Option<T>,
            name: fn(T) -> &'static str,
        ) {
            for (v, ns) in names {
                assert_eq!(name(*v), ns[0]);
                for n in *ns {
                    assert_eq!(parse(n), Some(*v), "{n}");
                }
                let json = serde_json::to_string(v).expect("serializes");
                assert_eq!(json.trim_matches('"'), ns[0], "{v:?}");
            }
            assert_eq!(parse("no such name"), None);
        }
        check(CommandMode::NAMES, CommandMode::parse, CommandMode::name);
        check(VarType::NAMES, VarType::parse, VarType::name);
        check(Profile::NAMES, Profile::parse, Profile::name);
        check(DesignKind::NAMES, DesignKind::parse, DesignKind::name);
        check(ModelKind::NAMES, ModelKind::parse, ModelKind::name);
        check(Target::NAMES, Target::parse, Target::name);
        check(
            OptimizerKind::NAMES,
            OptimizerKind::parse,
            OptimizerKind::name,
        );
        check(ImputeMethod::NAMES, ImputeMethod::parse, ImputeMethod::name);
    }
}
