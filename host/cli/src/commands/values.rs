//! The quantities of the `stride` command's numeric options, as clap value parsers
//! (`#[arg(long, value_parser = values::seconds)]`): each takes a finite number within its
//! physical range and refuses any other, naming the quantity, its unit and range, and what was
//! given, before the command does anything.
//!
//! Each range is stated once, here or (a person's height and mass, a measured body length) in
//! the crate that checks it again.

use stride_core::body::{HEIGHT_RANGE_M, MASS_RANGE_KG};
use stride_msk::builtin::DIMENSION_RANGE_M;

/// The longest session stride takes, and the latest time within one, s: 7 days.
const WEEK_S: f64 = 7.0 * 24.0 * 3600.0;
/// The largest weight of a term in a criterion or fit, relative to the others' 1.
const MAX_WEIGHT: f64 = 1e6;
/// Activations and ramp starts: fractions, at least 0 and less than 1.
const BELOW_ONE: (End, End) = (End::Incl(0.0), End::Excl(1.0));

/// Why an option's value was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum BadValue {
    /// Not a number, or out of the quantity's range.
    #[error("{given:?} is not {quantity}: give {range}")]
    Range {
        /// The text given.
        given: String,
        /// What the option holds, with its article: "a duration".
        quantity: &'static str,
        /// Its unit and range: "seconds, finite, more than 0 and at most 604800".
        range: String,
    },
    /// A NAME=VALUE option without its `=` or its name.
    #[error("{given:?} is not {form}: give a name, =, and {range}")]
    Pair {
        /// The text given.
        given: String,
        /// The form it takes: "NAME=W".
        form: &'static str,
        /// The value's unit and range, as in [`BadValue::Range`].
        range: String,
    },
    /// A NAME=VALUE option whose value is refused.
    #[error("{name}: {value}")]
    PairValue {
        /// The name given.
        name: String,
        /// Why its value was refused.
        value: Box<BadValue>,
    },
}

/// One end of a range.
#[derive(Clone, Copy, Debug)]
enum End {
    /// The end itself is in the range.
    Incl(f64),
    /// The end itself is not.
    Excl(f64),
}

/// A real quantity: what it is, its unit, its range.
struct Real {
    quantity: &'static str,
    unit: &'static str,
    range: (End, End),
}

impl Real {
    /// `text` as this quantity, or why not.
    fn parse(&self, text: &str) -> Result<f64, BadValue> {
        text.trim()
            .parse::<f64>()
            .ok()
            .filter(|v| self.holds(*v))
            .ok_or_else(|| self.refuse(text, ""))
    }

    /// Whether `v` is finite and within the range.
    fn holds(&self, v: f64) -> bool {
        let above = match self.range.0 {
            End::Incl(lo) => v >= lo,
            End::Excl(lo) => v > lo,
        };
        let below = match self.range.1 {
            End::Incl(hi) => v <= hi,
            End::Excl(hi) => v < hi,
        };
        v.is_finite() && above && below
    }

    /// The error for `text`, its range followed by `more`.
    fn refuse(&self, text: &str, more: &str) -> BadValue {
        BadValue::Range {
            given: text.to_string(),
            quantity: self.quantity,
            range: format!("{}{more}", self.range_text()),
        }
    }

    /// The unit and the range: "seconds, finite, more than 0 and at most 604800".
    fn range_text(&self) -> String {
        let lo = match self.range.0 {
            End::Incl(lo) => format!("at least {lo}"),
            End::Excl(lo) => format!("more than {lo}"),
        };
        let hi = match self.range.1 {
            End::Incl(hi) => format!("at most {hi}"),
            End::Excl(hi) => format!("less than {hi}"),
        };
        format!("{}, finite, {lo} and {hi}", self.unit)
    }
}

/// A count: what it counts, and its range, inclusive.
struct Whole {
    quantity: &'static str,
    unit: &'static str,
    range: (u64, u64),
}

impl Whole {
    /// `text` as this count, converted to `T`, or why not.
    fn parse<T: TryFrom<u64>>(&self, text: &str) -> Result<T, BadValue> {
        let (lo, hi) = self.range;
        text.trim()
            .parse::<u64>()
            .ok()
            .filter(|n| (lo..=hi).contains(n))
            .and_then(|n| T::try_from(n).ok())
            .ok_or_else(|| BadValue::Range {
                given: text.to_string(),
                quantity: self.quantity,
                range: format!(
                    "a whole number{}, at least {lo} and at most {hi}",
                    self.unit
                ),
            })
    }
}

/// A body height ([`HEIGHT_RANGE_M`]).
const HEIGHT: Real = Real {
    quantity: "a body height",
    unit: "metres",
    range: (End::Incl(HEIGHT_RANGE_M.0), End::Incl(HEIGHT_RANGE_M.1)),
};

/// A body mass ([`MASS_RANGE_KG`]).
const MASS: Real = Real {
    quantity: "a body mass",
    unit: "kilograms",
    range: (End::Incl(MASS_RANGE_KG.0), End::Incl(MASS_RANGE_KG.1)),
};

/// `--seconds` of a session: a duration, more than 0 s and at most [`WEEK_S`].
pub fn seconds(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a duration",
        unit: "seconds",
        range: (End::Excl(0.0), End::Incl(WEEK_S)),
    }
    .parse(text)
}

/// `--calibrate`: the N-pose window the hub calibrates on, 0.05 s to a minute.
pub fn calibration_s(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a calibration window",
        unit: "seconds",
        range: (End::Incl(0.05), End::Incl(60.0)),
    }
    .parse(text)
}

/// `--seconds` of `stride demo` and `stride simulate`: simulated time, its 2 s of standing in
/// N-pose and some walking, at most an hour.
pub fn simulated_s(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a simulated duration",
        unit: "seconds",
        range: (End::Excl(2.5), End::Incl(3600.0)),
    }
    .parse(text)
}

/// `--seconds` of `stride bench qemu`: the simulated walk after 1 s of standing, 2 s to ten
/// minutes (the firmware runs slower than real time under QEMU).
pub fn bench_walk_s(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a simulated walk",
        unit: "seconds",
        range: (End::Incl(2.0), End::Incl(600.0)),
    }
    .parse(text)
}

/// `--start`, `--end`: a time in a trial, 0 s to [`WEEK_S`].
pub fn time_s(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a time",
        unit: "seconds",
        range: (End::Incl(0.0), End::Incl(WEEK_S)),
    }
    .parse(text)
}

/// `--contact-continuity`: off, or a time constant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeConstant {
    /// `off`.
    Off,
    /// A time constant, s.
    Seconds(f64),
}

/// `--contact-continuity`: `off`, or a time constant more than 0 s and at most a minute.
pub fn time_constant_or_off(text: &str) -> Result<TimeConstant, BadValue> {
    if text.trim() == "off" {
        return Ok(TimeConstant::Off);
    }
    let tau = Real {
        quantity: "a time constant",
        unit: "seconds",
        range: (End::Excl(0.0), End::Incl(60.0)),
    };
    tau.parse(text)
        .map(TimeConstant::Seconds)
        .map_err(|_| tau.refuse(text, ", or off"))
}

/// `--height` (model): a person's height, [`HEIGHT_RANGE_M`].
pub fn height_m(text: &str) -> Result<f64, BadValue> {
    HEIGHT.parse(text)
}

/// `--height` (the hub, an import): [`height_m`] in single precision.
pub fn height_m_f32(text: &str) -> Result<f32, BadValue> {
    // The range's ends are exact in f32, so a height within it stays within it.
    height_m(text).map(|h| h as f32)
}

/// `--mass` (model): a person's mass, [`MASS_RANGE_KG`].
pub fn mass_kg(text: &str) -> Result<f64, BadValue> {
    MASS.parse(text)
}

/// `--mass` (the hub, an import): [`mass_kg`] in single precision.
pub fn mass_kg_f32(text: &str) -> Result<f32, BadValue> {
    mass_kg(text).map(|m| m as f32)
}

/// A measured body length (`--foot-length`, `--hip-height`, …): more than 0, at most the
/// built-in model's [`DIMENSION_RANGE_M`] end.
pub fn body_length_m(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a body length",
        unit: "metres",
        range: (
            End::Excl(DIMENSION_RANGE_M.0),
            End::Incl(DIMENSION_RANGE_M.1),
        ),
    }
    .parse(text)
}

/// `--contact-height`: a foot point's activation height above the floor, more than 0, at most
/// 1 m.
pub fn contact_height_m(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a contact height",
        unit: "metres",
        range: (End::Excl(0.0), End::Incl(1.0)),
    }
    .parse(text)
}

/// `--contact-speed`: a foot point's activation speed, more than 0, at most 10 m/s (faster
/// than a sprinter's swinging foot).
pub fn contact_speed_m_s(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a contact speed",
        unit: "metres per second",
        range: (End::Excl(0.0), End::Incl(10.0)),
    }
    .parse(text)
}

/// `--contact-strength`: a contact actuator's strength, more than 0, at most 10 body weights
/// (running's peaks are about 3).
pub fn body_weights(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a contact strength",
        unit: "body weights",
        range: (End::Excl(0.0), End::Incl(10.0)),
    }
    .parse(text)
}

/// `--lowpass-hz`: a low-pass cut-off, more than 0 and at most 1 kHz (the sensors' rate).
pub fn cutoff_hz(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a cut-off frequency",
        unit: "hertz (Hz)",
        range: (End::Excl(0.0), End::Incl(1000.0)),
    }
    .parse(text)
}

/// `eval orientation --sensor-delay-ms`: a sensor's latency, 0 (none) to 100 ms (a sensor's
/// filter delay is a few milliseconds).
pub fn latency_ms(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a latency",
        unit: "milliseconds (ms)",
        range: (End::Incl(0.0), End::Incl(100.0)),
    }
    .parse(text)
}

/// `--min-activation`: a muscle activation, [`BELOW_ONE`].
pub fn activation(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a muscle activation",
        unit: "a fraction",
        range: BELOW_ONE,
    }
    .parse(text)
}

/// `--contact-ramp`: where the ramps start, a fraction of the thresholds, [`BELOW_ONE`].
pub fn ramp_fraction(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a ramp start",
        unit: "a fraction of the thresholds",
        range: BELOW_ONE,
    }
    .parse(text)
}

/// A weight that may be 0 (`--limb-axial-weight`), at most [`MAX_WEIGHT`].
pub fn weight(text: &str) -> Result<f64, BadValue> {
    WEIGHT.parse(text)
}

/// A weight of a criterion's term (`--residual-weight`, `--friction-edge-weight`): more than
/// 0, at most [`MAX_WEIGHT`].
pub fn positive_weight(text: &str) -> Result<f64, BadValue> {
    Real {
        quantity: "a weight",
        unit: "a multiple of the others' 1",
        range: (End::Excl(0.0), End::Incl(MAX_WEIGHT)),
    }
    .parse(text)
}

/// A weight, at least 0 and at most [`MAX_WEIGHT`].
const WEIGHT: Real = Real {
    quantity: "a weight",
    unit: "a multiple of the others' 1",
    range: (End::Incl(0.0), End::Incl(MAX_WEIGHT)),
};

/// A held coordinate's value: degrees for a rotation (at most a turn either way), m for a
/// translation.
const COORDINATE: Real = Real {
    quantity: "a coordinate value",
    unit: "degrees (metres for a translation)",
    range: (End::Incl(-360.0), End::Incl(360.0)),
};

/// `NAME=VALUE`: the name, and the value as `quantity`.
fn pair(text: &str, form: &'static str, quantity: &Real) -> Result<(String, f64), BadValue> {
    let refuse = || BadValue::Pair {
        given: text.to_string(),
        form,
        range: quantity.range_text(),
    };
    let (name, value) = text.split_once('=').ok_or_else(refuse)?;
    let name = name.trim();
    if name.is_empty() {
        return Err(refuse());
    }
    let v = quantity.parse(value).map_err(|e| BadValue::PairValue {
        name: name.to_string(),
        value: Box::new(e),
    })?;
    Ok((name.to_string(), v))
}

/// `ik --weight NAME=W`: a marker's name and its [`weight`].
pub fn marker_weight(text: &str) -> Result<(String, f64), BadValue> {
    pair(text, "NAME=W", &WEIGHT)
}

/// `ik --fixed COORD=VALUE`: a coordinate's name and the value it is held at, degrees or m,
/// at most 360 either way.
pub fn held_coordinate(text: &str) -> Result<(String, f64), BadValue> {
    pair(text, "COORD=VALUE", &COORDINATE)
}

/// `--threads`: worker threads, 1 to 256.
pub fn threads(text: &str) -> Result<usize, BadValue> {
    Whole {
        quantity: "a thread count",
        unit: " of threads",
        range: (1, 256),
    }
    .parse(text)
}

/// `--repeat`: repetitions of a benchmark, 1 to 1000.
pub fn repeat(text: &str) -> Result<usize, BadValue> {
    Whole {
        quantity: "a repetition count",
        unit: " of runs",
        range: (1, 1000),
    }
    .parse(text)
}

/// `--exponent`, `--contact-exponent`: the recruitment criterion's exponent, 2 or 3 (the
/// criteria the recruitment solves).
pub fn exponent(text: &str) -> Result<u32, BadValue> {
    Whole {
        quantity: "a criterion exponent",
        unit: "",
        range: (2, 3),
    }
    .parse(text)
}

/// `--seed`: a seed of the sensors' noise and bias, any 64-bit whole number.
pub fn seed(text: &str) -> Result<u64, BadValue> {
    Whole {
        quantity: "a seed",
        unit: "",
        range: (0, u64::MAX),
    }
    .parse(text)
}

/// `--baud`: a serial baud rate, 300 to 12 Mbaud (the fastest USB-serial bridges).
pub fn baud(text: &str) -> Result<u32, BadValue> {
    Whole {
        quantity: "a baud rate",
        unit: " of bits per second",
        range: (300, 12_000_000),
    }
    .parse(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The text of `v` (a range end) nudged by a relative `by`.
    fn nudged(v: f64, by: f64) -> String {
        if v == 0.0 {
            format!("{by:e}")
        } else {
            format!("{}", v * (1.0 + by * v.signum()))
        }
    }

    /// `parse` takes `lo` and `hi` (or refuses them, where `open`) and refuses just outside.
    fn bounds<T>(parse: fn(&str) -> Result<T, BadValue>, lo: (f64, bool), hi: (f64, bool)) {
        let (lo, lo_open) = lo;
        let (hi, hi_open) = hi;
        assert_eq!(parse(&lo.to_string()).is_ok(), !lo_open, "{lo}");
        assert_eq!(parse(&hi.to_string()).is_ok(), !hi_open, "{hi}");
        assert!(parse(&nudged(lo, -1e-9)).is_err(), "below {lo}");
        assert!(parse(&nudged(hi, 1e-9)).is_err(), "above {hi}");
        assert!(parse(&nudged(lo, 1e-9)).is_ok(), "just above {lo}");
        assert!(parse(&nudged(hi, -1e-9)).is_ok(), "just below {hi}");
        for bad in ["nan", "inf", "-inf", "1e300", "-1e300", "", "x", "1,5"] {
            assert!(parse(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn each_real_quantity_takes_its_range_ends_and_refuses_just_outside() {
        bounds(seconds, (0.0, true), (WEEK_S, false));
        bounds(calibration_s, (0.05, false), (60.0, false));
        bounds(simulated_s, (2.5, true), (3600.0, false));
        bounds(bench_walk_s, (2.0, false), (600.0, false));
        bounds(time_s, (0.0, false), (WEEK_S, false));
        bounds(
            height_m,
            (HEIGHT_RANGE_M.0, false),
            (HEIGHT_RANGE_M.1, false),
        );
        bounds(
            height_m_f32,
            (HEIGHT_RANGE_M.0, false),
            (HEIGHT_RANGE_M.1, false),
        );
        bounds(mass_kg, (MASS_RANGE_KG.0, false), (MASS_RANGE_KG.1, false));
        bounds(
            mass_kg_f32,
            (MASS_RANGE_KG.0, false),
            (MASS_RANGE_KG.1, false),
        );
        bounds(body_length_m, (0.0, true), (DIMENSION_RANGE_M.1, false));
        bounds(contact_height_m, (0.0, true), (1.0, false));
        bounds(contact_speed_m_s, (0.0, true), (10.0, false));
        bounds(body_weights, (0.0, true), (10.0, false));
        bounds(cutoff_hz, (0.0, true), (1000.0, false));
        bounds(activation, (0.0, false), (1.0, true));
        bounds(ramp_fraction, (0.0, false), (1.0, true));
        bounds(weight, (0.0, false), (MAX_WEIGHT, false));
        bounds(positive_weight, (0.0, true), (MAX_WEIGHT, false));
        let held = |t: &str| held_coordinate(&format!("knee_angle_r={t}")).map(|p| p.1);
        bounds(held, (-360.0, false), (360.0, false));
        let weighed = |t: &str| marker_weight(&format!("R.ASIS={t}")).map(|p| p.1);
        bounds(weighed, (0.0, false), (MAX_WEIGHT, false));
        let tau = |t: &str| time_constant_or_off(t);
        bounds(tau, (0.0, true), (60.0, false));
    }

    #[test]
    fn the_refusal_names_the_quantity_the_range_with_its_unit_and_the_value_given() {
        let e = seconds("nan").unwrap_err().to_string();
        assert_eq!(
            e,
            "\"nan\" is not a duration: give seconds, finite, more than 0 and at most 604800"
        );
        let e = height_m("0").unwrap_err().to_string();
        assert!(
            e.contains("\"0\" is not a body height") && e.contains("metres, finite"),
            "{e}"
        );
        let e = threads("0").unwrap_err().to_string();
        assert_eq!(
            e,
            "\"0\" is not a thread count: give a whole number of threads, at least 1 and at most 256"
        );
        let e = time_constant_or_off("0").unwrap_err().to_string();
        assert!(e.ends_with("at most 60, or off"), "{e}");
    }

    #[test]
    fn each_count_takes_its_range_ends_and_refuses_just_outside() {
        assert_eq!(threads("1"), Ok(1));
        assert_eq!(threads("256"), Ok(256));
        assert!(threads("0").is_err() && threads("257").is_err());
        assert_eq!(repeat("1"), Ok(1));
        assert_eq!(repeat("1000"), Ok(1000));
        assert!(repeat("0").is_err() && repeat("1001").is_err());
        assert_eq!(exponent("2"), Ok(2));
        assert_eq!(exponent("3"), Ok(3));
        assert!(exponent("1").is_err() && exponent("4").is_err());
        assert_eq!(baud("300"), Ok(300));
        assert_eq!(baud("12000000"), Ok(12_000_000));
        assert!(baud("299").is_err() && baud("12000001").is_err());
        assert_eq!(seed("0"), Ok(0));
        assert_eq!(seed("18446744073709551615"), Ok(u64::MAX));
        assert!(seed("18446744073709551616").is_err());
        for bad in ["", "-1", "1.5", "nan", "inf", "1e3", "x"] {
            assert!(threads(bad).is_err(), "{bad:?} accepted");
            assert!(seed(bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn pairs_need_a_name_and_an_equals_sign_and_a_time_constant_may_be_off() {
        assert_eq!(marker_weight("R.ASIS=10"), Ok(("R.ASIS".into(), 10.0)));
        assert_eq!(
            held_coordinate(" subtalar_angle_r = -5"),
            Ok(("subtalar_angle_r".into(), -5.0))
        );
        for bad in ["R.ASIS", "=10", " =10", ""] {
            assert!(
                matches!(marker_weight(bad), Err(BadValue::Pair { .. })),
                "{bad:?}"
            );
        }
        let e = held_coordinate("knee_angle_r").unwrap_err().to_string();
        assert!(
            e.starts_with("\"knee_angle_r\" is not COORD=VALUE: give a name, =, and degrees"),
            "{e}"
        );
        let e = marker_weight("A=heavy").unwrap_err().to_string();
        assert!(e.starts_with("A: \"heavy\" is not a weight"), "{e}");
        assert_eq!(time_constant_or_off("off"), Ok(TimeConstant::Off));
        assert_eq!(
            time_constant_or_off("0.05"),
            Ok(TimeConstant::Seconds(0.05))
        );
    }
}
