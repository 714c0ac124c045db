//! Read-only access to what the high level has learnt ([`crate::residual::learnt`]).

use super::HighLevelDiagnoser;
use crate::residual::learnt::Learnt;

impl HighLevelDiagnoser {
    /// The learnt quantities of the residual generator now.
    pub fn learnt(&self) -> Learnt {
        self.residuals.learnt()
    }
}
