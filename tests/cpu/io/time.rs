//! The nanosecond clock: `seconds_to_nanos(nanos_to_seconds(n)) == n`, quantised times are
//! fixed points, and simulated times survive a recording.

use inhand::io::time::{
    nanos_to_seconds, nanos_to_stamp, origin_of, quantize_seconds, seconds_to_nanos,
    stamp_to_nanos, MAX_NANOS,
};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn round_trips(n: i64) {
    let s = nanos_to_seconds(n);
    assert_eq!(seconds_to_nanos(s).unwrap(), n, "{n} ns -> {s:e} s");
    assert_eq!(quantize_seconds(s).unwrap(), s, "{s:e} is a fixed point");
}

#[test]
fn nanoseconds_round_trip_exactly_over_the_whole_range() {
    // Every nanosecond of the first 2 ms, and of 2 ms around 30 s, 1 h and the limit.
    for start in [0, 30_000_000_000, 3_600_000_000_000, MAX_NANOS - 2_000_000] {
        for n in start..start + 2_000_000 {
            round_trips(n);
            round_trips(-n);
        }
    }
    let mut rng = StdRng::seed_from_u64(7);
    for _ in 0..1_000_000 {
        round_trips(rng.random_range(-MAX_NANOS..=MAX_NANOS));
    }
}

#[test]
fn simulated_f32_times_read_back_as_the_times_the_tracker_gets() {
    // The times `inhand simulate` produces at any rate: k * (1 / rate) in f32.
    for rate in [20.0f32, 1000.0, 33.3] {
        let dt = 1.0 / rate;
        for k in 0..=(60.0 * rate) as usize {
            let t = k as f32 * dt;
            let tracker_time = quantize_seconds(f64::from(t)).unwrap();
            let stamp = seconds_to_nanos(f64::from(t)).unwrap();
            assert_eq!(nanos_to_seconds(stamp), tracker_time);
            assert!((tracker_time - f64::from(t)).abs() <= 0.5e-9 + 1e-12);
        }
    }
}

#[test]
fn times_off_the_nanosecond_grid_go_to_the_nearest_nanosecond() {
    // 0.05f32 is 0.0500000007450580596923828125 s: between 50,000,000 and 50,000,001 ns.
    let t = f64::from(0.05f32);
    assert_eq!(seconds_to_nanos(t).unwrap(), 50_000_001);
    assert_eq!(quantize_seconds(t).unwrap(), 0.050000001);
    assert_ne!(
        quantize_seconds(t).unwrap(),
        t,
        "the f32 time itself is not on the grid"
    );
}

#[test]
fn stamps_and_origins() {
    assert_eq!(
        stamp_to_nanos(1_700_000_000, 5).unwrap(),
        1_700_000_000_000_000_005
    );
    assert!(stamp_to_nanos(1, 1_000_000_000)
        .unwrap_err()
        .to_string()
        .contains("nanosec 1000000000"));
    assert_eq!(nanos_to_stamp(-1).unwrap(), (-1, 999_999_999));
    assert_eq!(nanos_to_stamp(1_500_000_000).unwrap(), (1, 500_000_000));
    assert!(nanos_to_stamp(i64::from(i32::MAX) * 2_000_000_000).is_err());
    assert_eq!(
        origin_of(1_700_000_000_123_456_789),
        1_700_000_000_000_000_000
    );
    assert_eq!(origin_of(0), 0);
    assert!(seconds_to_nanos(f64::NAN).is_err());
    assert!(seconds_to_nanos(2e6)
        .unwrap_err()
        .to_string()
        .contains("2^50"));
}
