//! Section 2: high-level residuals against the simulator.
