//! `wheeldiag.Diagnoser`: the streaming diagnosis ([`wheeldiag_session::stream`]) stepped from
//! the caller's own simulation loop, one sample per call.

use crate::convert::{self, Source, event_dict};
use crate::errors::{self, Class};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use wheeldiag_core::{MotorId, VehicleSample};
use wheeldiag_session::diagnose_run::{LOWLEVEL_TRACE, RESIDUAL_TRACE};
use wheeldiag_session::stream::StreamDiagnosis;
use wheeldiag_sim::scenario::ScenarioKind;

/// The motor names, in slot order: the wheels, then the bench motor.
const MOTOR_NAMES: [&str; 5] = ["fl", "fr", "rl", "rr", "bench"];

/// The streaming diagnoser: the integrated diagnoser of a vehicle (or the low level of one
/// motor on a bench) fed one sample per call from your own simulation loop.
///
/// Build it from a recording's meta (a dict in the form of meta.toml, a path to one, or its
/// TOML text): ``Diagnoser(meta)``; or by its parts: ``Diagnoser(vehicle="e-class-sedan",
/// motor="ac6-100kw-ipmsm", diagnosis={...})``; or ``Diagnoser.bench(motor=...)`` for one
/// motor on a bench. ``park``, ``rates``, ``inverter`` and ``voltage_delay_samples`` are the
/// meta.toml entries of the same names (spec/channels.md): the angle convention of ``theta``
/// (``"q-on-a"``, the default, or ``"d-on-a"``), the sample rates (Hz), the drive's inverter
/// (``{"dead_time": 0.0}`` for an ideal one; undeclared, its dead time is learnt), and the
/// samples by which the drive applies ``vd``, ``vq`` late.
///
/// Each step returns the event changes of that step, a list of dicts: the event's fields as in
/// diagnosis.json plus ``"change"``: ``"began"`` or ``"ended"``. On a vehicle, the integrated
/// decision over a motor's events (seed paper Table 6) is taken at the next vehicle step, so
/// ``step_motor`` returns ``[]`` there and the motor's events come from ``step_vehicle``; on a
/// bench they come from ``step_motor``. Times must increase per stream (the vehicle, each
/// motor); stepped in a recording's order (at one instant the vehicle sample first, then the
/// motors in wheel order), it gives ``wheeldiag.diagnose``'s events exactly.
#[pyclass(module = "wheeldiag", name = "Diagnoser")]
pub struct Diagnoser {
    inner: StreamDiagnosis,
    /// The motor names as interned Python strings, in slot order.
    names: [Py<PyString>; 5],
    /// What each slot is on this diagnoser (`None`: not one of its motors).
    ids: [Option<MotorId>; 5],
}

fn hardware(v: Option<&Bound<'_, PyAny>>, what: &str) -> PyResult<Option<toml::Value>> {
    let Some(v) = v else { return Ok(None) };
    if let Ok(s) = v.cast::<PyString>() {
        let mut t = toml::Table::new();
        t.insert("preset".into(), s.to_cow()?.into_owned().into());
        return Ok(Some(toml::Value::Table(t)));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        return Ok(Some(toml::Value::Table(convert::dict_to_table(
            d,
            what,
            Class::Scenario,
        )?)));
    }
    Err(errors::input(
        Class::Scenario,
        format!("{what}: expected a preset name or a dict of preset and overrides"),
    ))
}

/// The parts of a meta given as keywords.
struct Parts<'a, 'py> {
    vehicle: Option<&'a Bound<'py, PyAny>>,
    motor: Option<&'a Bound<'py, PyAny>>,
    diagnosis: Option<&'a Bound<'py, PyDict>>,
    park: Option<String>,
    rates: Option<&'a Bound<'py, PyDict>>,
    inverter: Option<&'a Bound<'py, PyDict>>,
    voltage_delay_samples: Option<i64>,
}

impl Parts<'_, '_> {
    fn any(&self) -> bool {
        self.vehicle.is_some()
            || self.motor.is_some()
            || self.diagnosis.is_some()
            || self.park.is_some()
            || self.rates.is_some()
            || self.inverter.is_some()
            || self.voltage_delay_samples.is_some()
    }

    fn table(&self, kind: ScenarioKind) -> PyResult<toml::Table> {
        let mut t = toml::Table::new();
        t.insert("kind".into(), kind.as_str().into());
        if let Some(p) = &self.park {
            t.insert("park".into(), p.clone().into());
        }
        if let Some(n) = self.voltage_delay_samples {
            t.insert("voltage_delay_samples".into(), n.into());
        }
        if let Some(v) = hardware(self.vehicle, "vehicle")? {
            t.insert("vehicle".into(), v);
        }
        if let Some(v) = hardware(self.motor, "motor")? {
            t.insert("motor".into(), v);
        }
        for (key, d) in [
            ("diagnosis", self.diagnosis),
            ("rates", self.rates),
            ("inverter", self.inverter),
        ] {
            if let Some(d) = d {
                t.insert(
                    key.into(),
                    toml::Value::Table(convert::dict_to_table(d, key, Class::Scenario)?),
                );
            }
        }
        Ok(t)
    }
}

impl Diagnoser {
    fn build(py: Python<'_>, src: Source) -> PyResult<Self> {
        let (meta, origin) = crate::load_meta(src)?;
        let inner = StreamDiagnosis::new(&meta, &origin)
            .map_err(|e| errors::session(crate::without_lines(e), Class::Scenario))?;
        let names = MOTOR_NAMES.map(|n| PyString::intern(py, n).unbind());
        let ids = MOTOR_NAMES.map(|n| inner.motor(n).ok());
        Ok(Diagnoser { inner, names, ids })
    }

    /// The motor called `wheel` (a str): interned names by identity, others by value.
    #[inline]
    fn motor(&self, wheel: &Bound<'_, PyAny>) -> PyResult<MotorId> {
        for (name, id) in self.names.iter().zip(&self.ids) {
            if wheel.is(name) {
                if let Some(id) = id {
                    return Ok(*id);
                }
            }
        }
        let name = match wheel.cast::<PyString>() {
            Ok(s) => s.to_cow()?.into_owned(),
            Err(_) => wheel.repr()?.to_cow()?.into_owned(),
        };
        self.inner
            .motor(&name)
            .map_err(|e| errors::session(e, Class::Sample))
    }

    fn changes<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        if self.inner.has_changes() {
            for c in self.inner.take_changes() {
                let d = event_dict(py, &c.event)?;
                d.set_item("change", if c.began { "began" } else { "ended" })?;
                list.append(d)?;
            }
        }
        Ok(list)
    }
}

#[pymethods]
impl Diagnoser {
    /// A diagnoser from a meta (dict, path or TOML text of meta.toml), or from keywords.
    #[new]
    #[pyo3(signature = (meta = None, *, vehicle = None, motor = None, diagnosis = None, park = None, rates = None, inverter = None, voltage_delay_samples = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        meta: Option<&Bound<'_, PyAny>>,
        vehicle: Option<&Bound<'_, PyAny>>,
        motor: Option<&Bound<'_, PyAny>>,
        diagnosis: Option<&Bound<'_, PyDict>>,
        park: Option<String>,
        rates: Option<&Bound<'_, PyDict>>,
        inverter: Option<&Bound<'_, PyDict>>,
        voltage_delay_samples: Option<i64>,
    ) -> PyResult<Self> {
        let parts = Parts {
            vehicle,
            motor,
            diagnosis,
            park,
            rates,
            inverter,
            voltage_delay_samples,
        };
        let src = match meta {
            Some(m) if parts.any() => {
                return Err(errors::input(
                    Class::Scenario,
                    format!(
                        "Diagnoser: give either a meta ({}) or its parts as keywords, not both",
                        m.repr()?
                    ),
                ));
            }
            Some(m) => convert::source(m, "meta", Class::Scenario)?,
            None => Source::Table(parts.table(ScenarioKind::Vehicle)?),
        };
        Self::build(py, src)
    }

    /// A motor-bench diagnoser (the low level of one motor, named ``"bench"``).
    #[staticmethod]
    #[pyo3(signature = (motor = None, *, diagnosis = None, park = None, rates = None, inverter = None, voltage_delay_samples = None))]
    fn bench(
        py: Python<'_>,
        motor: Option<&Bound<'_, PyAny>>,
        diagnosis: Option<&Bound<'_, PyDict>>,
        park: Option<String>,
        rates: Option<&Bound<'_, PyDict>>,
        inverter: Option<&Bound<'_, PyDict>>,
        voltage_delay_samples: Option<i64>,
    ) -> PyResult<Self> {
        let parts = Parts {
            vehicle: None,
            motor,
            diagnosis,
            park,
            rates,
            inverter,
            voltage_delay_samples,
        };
        Self::build(py, Source::Table(parts.table(ScenarioKind::MotorBench)?))
    }

    /// ``"vehicle"`` or ``"motor-bench"``.
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind().as_str()
    }

    /// The motor names this diagnoser takes: ``["fl", "fr", "rl", "rr"]`` or ``["bench"]``.
    #[getter]
    fn wheels(&self) -> Vec<&'static str> {
        MOTOR_NAMES
            .iter()
            .zip(&self.ids)
            .filter(|(_, id)| id.is_some())
            .map(|(n, _)| *n)
            .collect()
    }

    /// Diagnoses one vehicle sample (channels of spec/channels.md; ``omega`` and
    /// ``torque_cmd`` in fl, fr, rl, rr order; ``vx_gps`` None or NaN before the first GPS
    /// fix). Returns the event changes of this step.
    #[pyo3(signature = (t, ax, ay, yaw_rate, vx, vx_gps, steer, omega, torque_cmd))]
    #[allow(clippy::too_many_arguments)]
    fn step_vehicle<'py>(
        &mut self,
        py: Python<'py>,
        t: f64,
        ax: f64,
        ay: f64,
        yaw_rate: f64,
        vx: f64,
        vx_gps: Option<f64>,
        steer: f64,
        omega: [f64; 4],
        torque_cmd: [f64; 4],
    ) -> PyResult<Bound<'py, PyList>> {
        let s = VehicleSample {
            t,
            ax,
            ay,
            yaw_rate,
            vx,
            vx_gps: vx_gps.unwrap_or(f64::NAN),
            steer,
            omega,
            torque_cmd,
        };
        self.inner
            .vehicle(&s)
            .map_err(|e| errors::session(e, Class::Sample))?;
        self.changes(py)
    }

    /// Diagnoses one sample of motor ``wheel`` (``"fl"`` ... ``"rr"``, or ``"bench"``):
    /// phase currents (A), rotor position (electrical rad, in the ``park`` convention),
    /// mechanical speed (rad/s), d-q voltage command (V). Returns the event changes of this
    /// step.
    #[pyo3(signature = (wheel, t, ia, ib, theta, omega_r, vd, vq))]
    #[allow(clippy::too_many_arguments)]
    fn step_motor<'py>(
        &mut self,
        py: Python<'py>,
        wheel: &Bound<'py, PyAny>,
        t: f64,
        ia: f64,
        ib: f64,
        theta: f64,
        omega_r: f64,
        vd: f64,
        vq: f64,
    ) -> PyResult<Bound<'py, PyList>> {
        let motor = self.motor(wheel)?;
        self.inner
            .motor_row(motor, &[t, ia, ib, theta, omega_r, vd, vq])
            .map_err(|e| errors::session(e, Class::Sample))?;
        self.changes(py)
    }

    /// The events so far, as in diagnosis.json (sorted by ``detected_at``; those in progress
    /// have ``cleared_at`` None).
    #[getter]
    fn events<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for e in self.inner.events() {
            list.append(event_dict(py, &e)?)?;
        }
        Ok(list)
    }

    /// The latest residuals, thresholds and estimates: the columns of the CLI's residual
    /// traces, ``residuals.csv`` (``r1`` ... ``r12``, ``th1`` ... ``th12``, ..., vehicle
    /// diagnosers only) and ``lowlevel_W.csv`` with the motor's name appended (``r13.fl``,
    /// ``th13.fl``, ..., or ``r13.bench``).
    fn residuals<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let run = self.inner.run();
        if let Some(row) = run.high_row() {
            for (name, v) in RESIDUAL_TRACE.iter().zip(row) {
                d.set_item(*name, v)?;
            }
        }
        for (motor, row) in run.low_rows() {
            for (name, v) in LOWLEVEL_TRACE.iter().zip(row) {
                d.set_item(format!("{name}.{motor}"), v)?;
            }
        }
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Diagnoser(kind={:?}, events={})",
            self.inner.kind().as_str(),
            self.inner.events().len()
        )
    }
}
