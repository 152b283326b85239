//! Enums of named choices (a fitness kind, a marker set, a suite's form, ...): their `ALL`, their
//! `name` and their `FromStr`, whose error names every choice, written once by
//! `named_choices!`.

/// `a, b or c`: the choices an error lists.
pub fn list(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => one.to_string(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

/// For an enum of named choices: `ALL` (in the order the error lists them), `name()` and a
/// `FromStr` whose error is ``unknown WHAT `x` (choose a, b or c)``.
macro_rules! named_choices {
    ($ty:ident, $what:literal, { $($variant:ident => $name:literal),+ $(,)? }) => {
        impl $ty {
            /// Every choice.
            pub const ALL: [$ty; [$($name),+].len()] = [$($ty::$variant),+];

            /// The choice's name, as flags and files write it.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl std::str::FromStr for $ty {
            type Err = String;
            fn from_str(s: &str) -> Result<Self, String> {
                Self::ALL.into_iter().find(|c| c.name() == s).ok_or_else(|| {
                    format!("unknown {} `{s}` (choose {})", $what, $crate::choices::list(&Self::ALL.map(|c| c.name())))
                })
            }
        }
    };
}

pub(crate) use named_choices;

#[cfg(test)]
mod tests {
    #[test]
    fn choices_are_listed_as_a_sentence() {
        assert_eq!(super::list(&["full", "quick", "small"]), "full, quick or small");
        assert_eq!(super::list(&["m", "mm"]), "m or mm");
        assert_eq!(super::list(&["one"]), "one");
        let e = "fast".parse::<crate::pso::fitness::FitnessKind>().unwrap_err();
        assert_eq!(e, "unknown fitness `fast` (choose overlap, dice or iou)");
    }
}
