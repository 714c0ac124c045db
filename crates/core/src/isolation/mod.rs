//! Fault isolation of the high level: the signature matrix of Table 2 ([`matrix`]), matching of
//! (partial) residual patterns against it ([`matching`]), and debouncing into events
//! ([`debounce`], generic over the fault id).

pub mod debounce;
pub mod matching;
pub mod matrix;

pub use debounce::{
    DebounceParams, Event, EventChange, EventChanges, EventContext, EventManager, Report,
};
pub use matching::{Isolation, isolate};
pub use matrix::{SignatureMatrix, TABLE2};
