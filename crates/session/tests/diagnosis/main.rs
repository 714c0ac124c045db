//! Diagnosis against the simulator: the integrated diagnoser fed by the test bench, checked
//! against the seed paper's tables and against fault-free driving. One test binary (one link):
//! `common` runs scenarios in memory, `high` covers section 2 (r1-r12, Table 2), `low`
//! section 3-4 (r13-r14, Table 3, Table 6).

mod common;
mod dem;
mod high;
mod low;
mod plausibility;
