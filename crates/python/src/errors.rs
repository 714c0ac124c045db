//! The package's exceptions, each a `ValueError`, and the mapping of the library crates'
//! errors onto them. The message is the CLI's (`error: {e:#}` without `error: `): the error and
//! its causes, naming the file, key, channel and line.

use pyo3::PyErr;
use pyo3::exceptions::PyValueError;
use wheeldiag_campaign::Chain;
use wheeldiag_session::ErrorKind;

pyo3::create_exception!(
    wheeldiag,
    WheeldiagError,
    PyValueError,
    "Base of wheeldiag's exceptions (a ValueError): bad input, named in the message."
);
pyo3::create_exception!(
    wheeldiag,
    ScenarioError,
    WheeldiagError,
    "A scenario, meta.toml or [diagnosis] table that does not validate; the message names the key and line."
);
pyo3::create_exception!(
    wheeldiag,
    RecordingError,
    WheeldiagError,
    "A recording (folder, log file or arrays) that cannot be diagnosed; the message names the log, channel and row."
);
pyo3::create_exception!(
    wheeldiag,
    SampleError,
    WheeldiagError,
    "A sample streamed into a Diagnoser that it cannot take (time not increasing, unknown wheel)."
);
pyo3::create_exception!(
    wheeldiag,
    CampaignError,
    WheeldiagError,
    "A campaign file that does not validate or a campaign that cannot run."
);

/// Which exception a call raises for errors of no more specific class.
#[derive(Clone, Copy, Debug)]
pub enum Class {
    /// [`ScenarioError`].
    Scenario,
    /// [`RecordingError`].
    Recording,
    /// [`SampleError`].
    Sample,
}

/// The message of `e` as the CLI prints it.
pub fn message(e: &(dyn std::error::Error + 'static)) -> String {
    Chain(e).to_string()
}

fn raise(class: Class, msg: String) -> PyErr {
    match class {
        Class::Scenario => ScenarioError::new_err(msg),
        Class::Recording => RecordingError::new_err(msg),
        Class::Sample => SampleError::new_err(msg),
    }
}

/// A session error as a Python exception; `default` for kinds that are not clearly one class
/// (a file that cannot be read: the scenario's or the recording's, as the call says).
pub fn session(e: wheeldiag_session::Error, default: Class) -> PyErr {
    let class = match e.kind() {
        ErrorKind::Scenario { .. } | ErrorKind::Settings { .. } | ErrorKind::Diagnoser(_) => {
            Class::Scenario
        }
        ErrorKind::Log(_)
        | ErrorKind::Row { .. }
        | ErrorKind::Map { .. }
        | ErrorKind::NoVehicleLog(_)
        | ErrorKind::NoMotorLog(_)
        | ErrorKind::ColumnLength { .. }
        | ErrorKind::MissingLog { .. }
        | ErrorKind::Can { .. }
        | ErrorKind::ClockRate { .. } => Class::Recording,
        ErrorKind::TimeOrder { .. }
        | ErrorKind::BadTime { .. }
        | ErrorKind::BenchHasNoVehicle { .. } => Class::Sample,
        _ => default,
    };
    raise(class, message(&e))
}

/// A campaign error as a Python exception.
pub fn campaign(e: wheeldiag_campaign::Error) -> PyErr {
    CampaignError::new_err(message(&e))
}

/// An error of input that the bindings check themselves.
pub fn input(class: Class, msg: impl Into<String>) -> PyErr {
    raise(class, msg.into())
}
