//! The names of the library's choices (solver method, form-factor method, image mode, tone
//! mapping, view-factor corrections), one list per enum for every front end: the command line
//! takes them as values (through `clap::ValueEnum`, behind the `clap` feature), Python as
//! strings. They are the kebab-case names of the scene format.

/// An enum whose values have names.
pub trait Named: Copy + PartialEq + 'static {
    /// Every value, in the order of the documentation.
    const ALL: &'static [Self];
    /// The value's name.
    fn name(self) -> &'static str;
    /// The value of a name.
    fn from_name(name: &str) -> Option<Self> {
        Self::ALL.iter().copied().find(|v| v.name() == name)
    }
    /// Every name, in the order of [`Named::ALL`].
    fn names() -> Vec<&'static str> {
        Self::ALL.iter().map(|v| v.name()).collect()
    }
}

/// Gives an enum its names: `as_str`, [`Named`], and with the `clap` feature `clap::ValueEnum`
/// (values without help text, as a derived one without doc comments).
macro_rules! named {
    ($t:ident { $($v:ident => $s:literal),* $(,)? }) => {
        impl $t {
            /// The name used in scene files, on the command line and in Python.
            pub fn as_str(self) -> &'static str {
                match self {
                    $($t::$v => $s),*
                }
            }
        }

        impl $crate::names::Named for $t {
            const ALL: &'static [$t] = &[$($t::$v),*];
            fn name(self) -> &'static str {
                self.as_str()
            }
        }

        #[cfg(feature = "clap")]
        impl clap::ValueEnum for $t {
            fn value_variants<'a>() -> &'a [Self] {
                <$t as $crate::names::Named>::ALL
            }
            fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
                Some(clap::builder::PossibleValue::new(self.as_str()))
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::Named;
    use crate::scene::{FormFactorMethod, RenderMode, SolverMethod, ToneMapping};

    fn agree<T: Named + serde::Serialize>() {
        for v in T::ALL {
            assert_eq!(serde_json::to_value(v).unwrap(), v.name());
            assert!(T::from_name(v.name()) == Some(*v));
        }
    }

    #[test]
    fn names_are_those_of_the_scene_format() {
        agree::<SolverMethod>();
        agree::<FormFactorMethod>();
        agree::<RenderMode>();
        agree::<ToneMapping>();
        agree::<crate::viewfactor::Correction>();
    }
}
