//! Sections 3-4: low-level residuals and the integrated decision against the simulator.
