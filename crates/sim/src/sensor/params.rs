//! `SensorParams`: noise, bias, resolution and latency of every measured channel
//! (`presets/sensors/*.toml`, with the source of each number).

use serde::{Deserialize, Serialize};

/// Sensor specification of one vehicle (and its four drives). Standard deviations are 1σ of
/// white noise per sample at the channel's rate; biases are drawn once per run from a normal
/// distribution of the given standard deviation; a resolution of 0 means no quantisation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorParams {
    /// Longitudinal acceleration noise, m/s².
    pub ax_noise_std: f64,
    /// Longitudinal acceleration bias (1σ over runs), m/s².
    pub ax_bias_std: f64,
    /// Lateral acceleration noise, m/s².
    pub ay_noise_std: f64,
    /// Lateral acceleration bias (1σ over runs), m/s².
    pub ay_bias_std: f64,
    /// Acceleration resolution (LSB), m/s².
    pub accel_resolution: f64,
    /// Yaw-rate noise, rad/s.
    pub yaw_rate_noise_std: f64,
    /// Yaw-rate bias (1σ over runs), rad/s.
    pub yaw_rate_bias_std: f64,
    /// Yaw-rate resolution, rad/s.
    pub yaw_rate_resolution: f64,
    /// Vehicle speed signal noise, m/s.
    pub vx_noise_std: f64,
    /// Vehicle speed signal resolution, m/s.
    pub vx_resolution: f64,
    /// GPS speed noise, m/s (per fix).
    pub gps_speed_noise_std: f64,
    /// GPS speed resolution, m/s.
    pub gps_speed_resolution: f64,
    /// Age of a GPS speed fix when it arrives, s (rounded to vehicle samples).
    pub gps_latency: f64,
    /// Front-wheel steering-angle noise, rad.
    pub steer_noise_std: f64,
    /// Front-wheel steering-angle resolution, rad.
    pub steer_resolution: f64,
    /// Wheel-speed noise, rad/s.
    pub wheel_speed_noise_std: f64,
    /// Wheel-speed resolution, rad/s.
    pub wheel_speed_resolution: f64,
    /// Phase-current sensor full scale as a multiple of the drive's peak current `i_max`, -.
    pub current_range_factor: f64,
    /// Phase-current ADC resolution, bits over ± full scale.
    pub current_adc_bits: f64,
    /// Phase-current noise as a fraction of full scale, -.
    pub current_noise_fraction: f64,
    /// Phase-current offset (1σ over runs) as a fraction of full scale, -.
    pub current_offset_fraction: f64,
    /// Rotor-position noise, electrical rad.
    pub position_noise_std: f64,
    /// Rotor-position resolution, bits per electrical turn.
    pub position_bits: f64,
    /// Rotor-position static alignment error (1σ over runs), electrical rad.
    pub position_offset_std: f64,
    /// Rotor-speed noise (speed estimate of the drive), rad/s.
    pub rotor_speed_noise_std: f64,
}

impl SensorParams {
    /// Checks every field; the error names the field.
    pub fn validate(&self) -> Result<(), (&'static str, String)> {
        let fields: [(&'static str, f64); 25] = [
            ("ax_noise_std", self.ax_noise_std),
            ("ax_bias_std", self.ax_bias_std),
            ("ay_noise_std", self.ay_noise_std),
            ("ay_bias_std", self.ay_bias_std),
            ("accel_resolution", self.accel_resolution),
            ("yaw_rate_noise_std", self.yaw_rate_noise_std),
            ("yaw_rate_bias_std", self.yaw_rate_bias_std),
            ("yaw_rate_resolution", self.yaw_rate_resolution),
            ("vx_noise_std", self.vx_noise_std),
            ("vx_resolution", self.vx_resolution),
            ("gps_speed_noise_std", self.gps_speed_noise_std),
            ("gps_speed_resolution", self.gps_speed_resolution),
            ("gps_latency", self.gps_latency),
            ("steer_noise_std", self.steer_noise_std),
            ("steer_resolution", self.steer_resolution),
            ("wheel_speed_noise_std", self.wheel_speed_noise_std),
            ("wheel_speed_resolution", self.wheel_speed_resolution),
            ("current_range_factor", self.current_range_factor),
            ("current_adc_bits", self.current_adc_bits),
            ("current_noise_fraction", self.current_noise_fraction),
            ("current_offset_fraction", self.current_offset_fraction),
            ("position_noise_std", self.position_noise_std),
            ("position_bits", self.position_bits),
            ("position_offset_std", self.position_offset_std),
            ("rotor_speed_noise_std", self.rotor_speed_noise_std),
        ];
        for (name, v) in fields {
            if !v.is_finite() || v < 0.0 {
                return Err((name, format!("must be finite and >= 0, got {v}")));
            }
        }
        if self.current_range_factor < 1.0 {
            return Err((
                "current_range_factor",
                format!(
                    "full scale must cover i_max (>= 1), got {}",
                    self.current_range_factor
                ),
            ));
        }
        if self.gps_latency > 1.0 {
            return Err((
                "gps_latency",
                format!("must be <= 1 s, got {}", self.gps_latency),
            ));
        }
        for (name, bits) in [
            ("current_adc_bits", self.current_adc_bits),
            ("position_bits", self.position_bits),
        ] {
            if bits > 32.0 || bits.fract() != 0.0 {
                return Err((
                    name,
                    format!("must be a whole number of bits <= 32 (0 = ideal), got {bits}"),
                ));
            }
        }
        Ok(())
    }
}
