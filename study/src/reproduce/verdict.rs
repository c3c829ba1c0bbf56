//! What a claim's check returns: the verdict and the numbers it rests on (shared by the
//! claims of `claims` and `claims_flow`).

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    Agrees,
    Disagrees,
    Undecided,
    /// The claim holds, but a model setting was chosen to make it hold (`grains study
    /// calibrate`): it is not a test of the model.
    Calibrated,
}

impl Verdict {
    pub fn word(self) -> &'static str {
        match self {
            Verdict::Agrees => "agrees",
            Verdict::Disagrees => "disagrees",
            Verdict::Undecided => "cannot decide",
            Verdict::Calibrated => "calibrated",
        }
    }
}

#[derive(Clone, Debug)]
pub struct Claim {
    pub id: &'static str,
    pub claim: &'static str,
    pub criterion: String,
    pub verdict: Verdict,
    pub evidence: String,
}
