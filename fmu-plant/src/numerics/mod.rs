//! Generic numerics, with nothing of the paper in them: LTI systems as cascades of sections
//! and their exact ZOH discretization (`lti`), and derivative-free minimization in a box
//! (`optim`). The plant's processes, reduction and simulation build on them, and so do the
//! controller's fractional operators, GA and tuning.

pub mod lti;
pub mod optim;
