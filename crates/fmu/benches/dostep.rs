//! One motor-unit step through the exported FMI 2.0 functions against the low-level step
//! alone, on the same samples (BENCHMARKS.md, issue 16: at most 200 ns over the low level).
//!
//! - `low_level_step`: `LowLevelDiagnoser::step` (what the FMU runs inside);
//! - `fmi2_do_step`: `fmi2SetReal` of the six inputs, then `fmi2DoStep`;
//! - `fmi2_step_and_outputs`: the same plus `fmi2GetReal` of r13, r14, th13, th14 and
//!   `fmi2GetInteger` of the three statuses: a master's whole exchange per step.
//!
//! Wall time: `cargo bench -p wheeldiag-fmu --bench dostep`. Instruction counts:
//! `WHEELDIAG_BENCH_STEPS=MODE:N valgrind --tool=callgrind target/release/deps/dostep-*`
//! runs N steps of MODE (`low`, `step`, `io`) and exits; the difference of two N gives the
//! instructions per step without the set-up.

use std::ffi::{CString, c_int, c_void};
use wheeldiag_core::lowlevel::LowLevelDiagnoser;
use wheeldiag_core::{MotorId, MotorSample};
use wheeldiag_fmu::ffi::fmi2;
use wheeldiag_fmu::package::{DEFAULTS_FILE, defaults_text, layout};
use wheeldiag_fmu::{Defaults, UnitKind};

const N: usize = 20_000;

/// One second of a fault-free drive at 20 kHz: 30 Hz electrical, 50 A.
fn samples(dt: f64) -> Vec<[f64; 7]> {
    (0..N)
        .map(|k| {
            let t = k as f64 * dt;
            let th = (t * 2.0 * std::f64::consts::PI * 30.0) % (2.0 * std::f64::consts::PI);
            let ia = 50.0 * th.cos();
            let ib = 50.0 * (th - 2.0 * std::f64::consts::PI / 3.0).cos();
            [t, ia, ib, th, 47.0, -5.0, 40.0]
        })
        .collect()
}

struct Fmu {
    c: *mut c_void,
    ins: [u32; 6],
    outs: [u32; 4],
    status: [u32; 3],
    dt: f64,
    k: usize,
}

fn fmu() -> Fmu {
    let d = Defaults::from_meta(None).unwrap();
    let l = layout(UnitKind::Motor, &d);
    let dir = std::env::temp_dir().join(format!("wheeldiag-fmu-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(DEFAULTS_FILE), defaults_text(&l)).unwrap();
    let name = CString::new("bench").unwrap();
    let guid = CString::new(l.guid()).unwrap();
    let uri = CString::new(format!("file://{}", dir.display())).unwrap();
    let vr = |n: &str| l.vr(n).unwrap() as u32;
    // SAFETY: valid strings, no callbacks; the instance lives for the whole bench.
    let c = unsafe {
        fmi2::fmi2Instantiate(
            name.as_ptr(),
            1,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0,
        )
    };
    assert!(!c.is_null());
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi2::fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), 0);
        assert_eq!(fmi2::fmi2EnterInitializationMode(c), 0);
        assert_eq!(fmi2::fmi2ExitInitializationMode(c), 0);
    }
    Fmu {
        c,
        ins: ["ia", "ib", "theta", "omega_r", "vd", "vq"].map(vr),
        outs: ["r13", "r14", "th13", "th14"].map(vr),
        status: ["fault.current_a", "fault.current_b", "fault.position"].map(vr),
        dt: d.motor.dt,
        k: 0,
    }
}

impl Fmu {
    #[inline(never)]
    fn step(&mut self, s: &[f64; 7]) -> c_int {
        let t = self.k as f64 * self.dt;
        self.k += 1;
        // SAFETY: a live instance, arrays of the lengths given.
        unsafe {
            fmi2::fmi2SetReal(self.c, self.ins.as_ptr(), 6, s[1..].as_ptr());
            fmi2::fmi2DoStep(self.c, t, self.dt, 1)
        }
    }

    #[inline(never)]
    fn step_io(&mut self, s: &[f64; 7], out: &mut [f64; 4], st: &mut [c_int; 3]) -> c_int {
        let r = self.step(s);
        // SAFETY: as above.
        unsafe {
            fmi2::fmi2GetReal(self.c, self.outs.as_ptr(), 4, out.as_mut_ptr());
            fmi2::fmi2GetInteger(self.c, self.status.as_ptr(), 3, st.as_mut_ptr());
        }
        r
    }
}

fn low() -> LowLevelDiagnoser {
    let d = Defaults::from_meta(None).unwrap();
    LowLevelDiagnoser::new(MotorId::Bench, d.motor.model, d.motor.config, d.motor.dt).unwrap()
}

#[inline(never)]
fn low_step(l: &mut LowLevelDiagnoser, k: usize, dt: f64, s: &[f64; 7]) -> f64 {
    let m = MotorSample {
        t: k as f64 * dt,
        ia: s[1],
        ib: s[2],
        theta: s[3],
        omega_r: s[4],
        vd: s[5],
        vq: s[6],
    };
    l.step(&m).r[0]
}

#[divan::bench]
fn low_level_step(b: divan::Bencher) {
    let dt = Defaults::from_meta(None).unwrap().motor.dt;
    let s = samples(dt);
    let mut l = low();
    let mut k = 0usize;
    b.bench_local(|| {
        let x = low_step(&mut l, k, dt, &s[k % N]);
        k += 1;
        x
    });
}

#[divan::bench]
fn fmi2_do_step(b: divan::Bencher) {
    let mut f = fmu();
    let s = samples(f.dt);
    b.bench_local(|| {
        let k = f.k;
        f.step(&s[k % N])
    });
}

#[divan::bench]
fn fmi2_step_and_outputs(b: divan::Bencher) {
    let mut f = fmu();
    let s = samples(f.dt);
    let mut out = [0.0; 4];
    let mut st = [0; 3];
    b.bench_local(|| {
        let k = f.k;
        f.step_io(&s[k % N], &mut out, &mut st)
    });
}

fn main() {
    if let Ok(spec) = std::env::var("WHEELDIAG_BENCH_STEPS") {
        let (mode, n) = spec.split_once(':').expect("MODE:N");
        let n: usize = n.parse().expect("a number of steps");
        let dt = Defaults::from_meta(None).unwrap().motor.dt;
        let s = samples(dt);
        let mut acc = 0.0;
        match mode {
            "low" => {
                let mut l = low();
                for k in 0..n {
                    acc += low_step(&mut l, k, dt, &s[k % N]);
                }
            }
            "step" => {
                let mut f = fmu();
                for k in 0..n {
                    acc += f64::from(f.step(&s[k % N]));
                }
            }
            "io" => {
                let mut f = fmu();
                let (mut out, mut st) = ([0.0; 4], [0; 3]);
                for k in 0..n {
                    acc += f64::from(f.step_io(&s[k % N], &mut out, &mut st)) + out[0];
                }
            }
            _ => panic!("MODE is low, step or io"),
        }
        println!("{mode} {n} {acc}");
        return;
    }
    divan::main();
}
