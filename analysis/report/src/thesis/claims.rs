//! The study's claims as data: each claim is a set of predicates over figures computed
//! in the run, and its verdict follows from which of them hold by one rule
//! ([`ClaimSpec::decide`]), never written in advance.

use crate::{Claim, Verdict};

/// A predicate over computed figures.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Check {
    /// The figures rise strictly (`up`) or fall strictly along the values varied.
    Monotone { figures: Vec<f64>, up: bool },
    /// `a < b`.
    Less { a: f64, b: f64 },
    /// Every figure within `tol` of `target`.
    AllNear {
        figures: Vec<f64>,
        target: f64,
        tol: f64,
    },
}

impl Check {
    /// The figures rise strictly along the values varied.
    pub(super) fn rises(figures: &[f64]) -> Check {
        Check::Monotone {
            figures: figures.to_vec(),
            up: true,
        }
    }

    /// The figures fall strictly along the values varied.
    pub(super) fn falls(figures: &[f64]) -> Check {
        Check::Monotone {
            figures: figures.to_vec(),
            up: false,
        }
    }

    /// `a < b`.
    pub(super) fn less(a: f64, b: f64) -> Check {
        Check::Less { a, b }
    }

    /// Whether the predicate holds (a `NaN` figure never satisfies it).
    pub(super) fn holds(&self) -> bool {
        match self {
            Check::Monotone { figures, up } => {
                figures
                    .windows(2)
                    .all(|w| if *up { w[1] > w[0] } else { w[1] < w[0] })
            }
            Check::Less { a, b } => a < b,
            Check::AllNear {
                figures,
                target,
                tol,
            } => figures.iter().all(|f| (f - target).abs() < *tol),
        }
    }
}

/// A claim as declared: its words, where it comes from, the evidence quoted (built from
/// the same figures as the checks), and the checks that decide it.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct ClaimSpec {
    /// The claim as tested.
    pub claim: String,
    /// Where it comes from.
    pub source: String,
    /// The figures quoted.
    pub evidence: String,
    /// Checks that must all hold, else the claim is contradicted.
    pub required: Vec<Check>,
    /// Checks that each support the claim: with the required ones holding, all of
    /// these holding confirm it, some qualify it, none give [`ClaimSpec::if_none`].
    pub supporting: Vec<Check>,
    /// The verdict when the required checks hold and no supporting one does.
    pub if_none: Verdict,
}

impl ClaimSpec {
    /// The verdict: contradicted when a required check fails; else confirmed when every
    /// supporting check holds (or there is none), qualified when some do, and
    /// [`ClaimSpec::if_none`] when none does.
    pub(super) fn decide(&self) -> Verdict {
        if !self.required.iter().all(Check::holds) {
            return Verdict::Contradicted;
        }
        let n = self.supporting.iter().filter(|c| c.holds()).count();
        if n == self.supporting.len() {
            Verdict::Confirmed
        } else if n > 0 {
            Verdict::Qualified
        } else {
            self.if_none
        }
    }

    /// The claim with its verdict.
    pub(super) fn decided(self) -> Claim {
        let verdict = self.decide();
        Claim {
            claim: self.claim,
            source: self.source,
            evidence: self.evidence,
            verdict,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn verdicts_follow_the_checks() {
        let yes = || Check::less(1.0, 2.0);
        let no = || Check::less(2.0, 1.0);
        let c = |required: Vec<Check>, supporting: Vec<Check>, if_none| ClaimSpec {
            claim: "c".into(),
            source: "s".into(),
            evidence: "e".into(),
            required,
            supporting,
            if_none,
        };
        let v = Verdict::Contradicted;
        assert_eq!(
            c(vec![], vec![yes(), yes()], v).decide(),
            Verdict::Confirmed
        );
        assert_eq!(c(vec![], vec![yes(), no()], v).decide(), Verdict::Qualified);
        assert_eq!(
            c(vec![], vec![no(), no()], v).decide(),
            Verdict::Contradicted
        );
        let q = Verdict::Qualified;
        assert_eq!(c(vec![], vec![no()], q).decide(), Verdict::Qualified);
        assert_eq!(
            c(vec![no()], vec![yes()], q).decide(),
            Verdict::Contradicted
        );
        assert_eq!(c(vec![yes()], vec![], v).decide(), Verdict::Confirmed);
        assert!(Check::rises(&[1.0, 2.0, 3.0]).holds());
        assert!(!Check::rises(&[1.0, 3.0, 2.0]).holds());
        assert!(Check::falls(&[3.0, 2.0]).holds());
        assert!(!Check::less(f64::NAN, 1.0).holds());
        let near = Check::AllNear {
            figures: vec![2.001, 1.999],
            target: 2.0,
            tol: 0.02,
        };
        assert!(near.holds());
    }
}
