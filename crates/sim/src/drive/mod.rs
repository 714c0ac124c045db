//! Four in-wheel IPMSM drives under field-oriented control (seed paper eqs. 30-32).
