//! Warnings: problems that do not stop a run but may make its result mean something else
//! than the user thinks (a scene with no light source, lines a loader skipped, a
//! command-line override that a sweep's own override replaced).
//!
//! One channel carries them from wherever they are found to the terminal and to
//! `report.json` `warnings`: producers [`Warnings::push`]; the code that is about to write
//! something calls [`Warnings::checkpoint`], which under `--strict` turns every warning so
//! far into one error (so a scripted sweep stops before it creates a directory) and
//! otherwise prints the warnings not printed yet.
use std::fmt;

use anyhow::Result;

/// The warnings of a run (or of a sweep being planned), with what to do with them.
#[derive(Clone, Debug, Default)]
pub struct Warnings {
    strict: bool,
    terminal: bool,
    items: Vec<String>,
    shown: usize,
}

impl Warnings {
    /// `strict`: every warning is an error at the next checkpoint (`--strict`);
    /// `terminal`: checkpoints print warnings to stderr (the command line; library
    /// callers and tests leave it off).
    pub fn new(strict: bool, terminal: bool) -> Self {
        Warnings { strict, terminal, items: Vec::new(), shown: 0 }
    }

    pub fn is_strict(&self) -> bool {
        self.strict
    }

    /// Records a warning; one already recorded (the same text) is not repeated.
    pub fn push(&mut self, warning: impl Into<String>) {
        let w = warning.into();
        if !self.items.contains(&w) {
            self.items.push(w);
        }
    }

    pub fn extend<S: Into<String>>(&mut self, warnings: impl IntoIterator<Item = S>) {
        for w in warnings {
            self.push(w);
        }
    }

    /// Every warning recorded, in order.
    pub fn items(&self) -> &[String] {
        &self.items
    }

    /// The same flags with no warnings yet (one run among several).
    pub fn fresh(&self) -> Self {
        Warnings::new(self.strict, self.terminal)
    }

    /// Under `--strict`, an error ([`StrictError`]) listing every warning recorded.
    pub fn check(&self) -> Result<()> {
        if self.strict && !self.items.is_empty() {
            return Err(StrictError(self.items.clone()).into());
        }
        Ok(())
    }

    /// [`Warnings::check`], then (not strict) prints the warnings not printed yet, when
    /// `terminal`.
    pub fn checkpoint(&mut self) -> Result<()> {
        self.check()?;
        if self.terminal {
            for w in &self.items[self.shown..] {
                eprintln!("warning: {w}");
            }
        }
        self.shown = self.items.len();
        Ok(())
    }
}

/// What `--strict` makes of warnings: one error that lists them all.
#[derive(Clone, Debug, PartialEq)]
pub struct StrictError(pub Vec<String>);

impl fmt::Display for StrictError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "--strict: {} warning(s), each an error under --strict", self.0.len())?;
        for w in &self.0 {
            write!(f, "\n  warning: {w}")?;
        }
        Ok(())
    }
}

impl std::error::Error for StrictError {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strict_turns_every_warning_into_one_error() {
        let mut w = Warnings::new(true, false);
        assert!(w.checkpoint().is_ok(), "no warning, no error");
        w.push("a");
        w.push("b");
        w.push("a");
        assert_eq!(w.items(), ["a", "b"], "a repeated warning is recorded once");
        let e = w.checkpoint().unwrap_err();
        assert_eq!(e.downcast_ref::<StrictError>(), Some(&StrictError(vec!["a".into(), "b".into()])));
        assert!(format!("{e}").contains("2 warning(s)") && format!("{e}").contains("warning: b"), "{e}");
        let mut lenient = Warnings::new(false, false);
        lenient.extend(["x"]);
        assert!(lenient.checkpoint().is_ok());
        assert_eq!(lenient.fresh().items().len(), 0);
        assert!(lenient.fresh().checkpoint().is_ok() && !lenient.fresh().is_strict());
    }
}
