//! Time stamps: integer nanoseconds (ROS `builtin_interfaces/Time`, MCAP log times) and the
//! tracker's `f64` seconds, converted so that the round trip is exact.
//!
//! A floor below both of its users: [`crate::io`] reads and writes stamps (and re-exports
//! this module as `io::time`), [`crate::sim`] gives its tracker the times a recording of the
//! run will carry ([`crate::sim::track::to_measurement`]), so that `sim` needs nothing of
//! `io`.
//!
//! The tracker takes differences of its times (process noise, slip budgets), so a recording
//! must give it back exactly the `f64` it would have been given in process. The conversion:
//!
//! - [`nanos_to_seconds`]`(n) = fl(n / 1e9)`: one correctly rounded IEEE division of two
//!   exactly representable numbers (`|n| <= MAX_NANOS < 2^53`).
//! - [`seconds_to_nanos`]`(x)`: the integer `n` with `nanos_to_seconds(n) == x` when there is
//!   one (searched among the integers next to `x · 1e9`), else the nearest integer.
//!
//! Why the round trip `seconds_to_nanos(nanos_to_seconds(n)) == n` holds for every
//! `|n| <= MAX_NANOS = 2^50`: `x = fl(n/1e9)` has a relative error of at most 2^-53, so
//! `|x · 1e9 − n| <= 2^-53 · |n| <= 1/8`, and `fl(x · 1e9)` adds at most 2^-53 · |x · 1e9|
//! <= 1/8 more: the rounded product is `n`, or a neighbour that the search checks. And
//! `nanos_to_seconds` is injective there: consecutive `n` differ by 1e-9 s while `x < 2^21`
//! s has an ulp of at most 2^-32 s < 1e-9 s, and a correctly rounded division is monotonic.
//! So [`quantize_seconds`]`(x) = nanos_to_seconds(seconds_to_nanos(x))` is idempotent, and a
//! time written as `seconds_to_nanos(x)` reads back as `quantize_seconds(x)` exactly.
//! `tests/cpu/io/time.rs` checks both over millions of values.
//!
//! Stamps in real recordings are Unix times (about 1.7e18 ns, beyond 2^53): readers subtract
//! an origin first ([`origin_of`]), so the tracker's seconds count from the recording's
//! start and stay exact.

use crate::{Error, Result};

/// Nanoseconds per second.
pub const NANOS_PER_SECOND: i64 = 1_000_000_000;

/// Largest |nanoseconds| converted exactly: 2^50 ns, about 13 days from the origin.
pub const MAX_NANOS: i64 = 1 << 50;

/// `fl(n / 1e9)`: seconds from nanoseconds, one correctly rounded division (module docs).
/// Exact in the sense of the module docs for `|n| <= MAX_NANOS`.
pub fn nanos_to_seconds(nanos: i64) -> f64 {
    nanos as f64 / 1e9
}

/// The nanoseconds of `seconds`: the integer that [`nanos_to_seconds`] maps to `seconds` if
/// there is one, else the nearest integer. Errors: a non-finite time or one beyond
/// [`MAX_NANOS`].
pub fn seconds_to_nanos(seconds: f64) -> Result<i64> {
    let limit = nanos_to_seconds(MAX_NANOS);
    if !seconds.is_finite() || seconds.abs() > limit {
        return Err(Error::invalid(
            "time",
            format!(
                "{seconds} s cannot be a stamp: times must be finite and within {limit:.0} s \
                 (2^50 ns) of the recording's origin"
            ),
        ));
    }
    let nearest = (seconds * 1e9).round() as i64;
    // The error bound of the module docs puts the exact preimage within ±1 of `nearest`;
    // ±2 costs nothing and leaves a margin.
    for delta in [0, -1, 1, -2, 2] {
        let candidate = nearest + delta;
        if nanos_to_seconds(candidate) == seconds {
            return Ok(candidate);
        }
    }
    Ok(nearest)
}

/// `nanos_to_seconds(seconds_to_nanos(seconds))`: the nearest time a nanosecond clock can
/// carry. A simulated run gives the tracker these times, so that its recording replays them
/// exactly. Errors as [`seconds_to_nanos`].
pub fn quantize_seconds(seconds: f64) -> Result<f64> {
    Ok(nanos_to_seconds(seconds_to_nanos(seconds)?))
}

/// The origin that readers subtract from absolute stamps: `first` rounded down to a whole
/// second (a recording that starts at 0, like a simulated one, keeps its times).
pub fn origin_of(first: i64) -> i64 {
    first.div_euclid(NANOS_PER_SECOND) * NANOS_PER_SECOND
}

/// A ROS `builtin_interfaces/Time` as integer nanoseconds since the epoch. Errors: a
/// `nanosec` of a second or more (the message is malformed).
pub fn stamp_to_nanos(sec: i32, nanosec: u32) -> Result<i64> {
    if i64::from(nanosec) >= NANOS_PER_SECOND {
        return Err(Error::invalid(
            "stamp",
            format!("nanosec {nanosec} must be below 1e9 (sec {sec})"),
        ));
    }
    Ok(i64::from(sec) * NANOS_PER_SECOND + i64::from(nanosec))
}

/// Integer nanoseconds as a ROS `(sec, nanosec)` pair. Errors: beyond the `int32` seconds of
/// `builtin_interfaces/Time`.
pub fn nanos_to_stamp(nanos: i64) -> Result<(i32, u32)> {
    let sec = nanos.div_euclid(NANOS_PER_SECOND);
    let nanosec = nanos.rem_euclid(NANOS_PER_SECOND) as u32;
    let sec = i32::try_from(sec).map_err(|_| {
        Error::invalid(
            "stamp",
            format!("{nanos} ns is outside the int32 seconds of a ROS time"),
        )
    })?;
    Ok((sec, nanosec))
}
