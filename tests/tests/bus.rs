//! The firmware's sensor path (drivers, scheduler, health monitor, hub) against stride-sim's
//! register-level bus: a clean walk, and every scripted fault with the firmware's counters
//! compared exactly to the faults the bus applied.

use std::cell::RefCell;
use stride_core::body::SEGMENT_COUNT;
use stride_core::protocol::{SegmentFrame, SensorStatus, Status};
use stride_firmware::drivers::Blocking;
use stride_firmware::sampler::{Phase, Sampler, SILENT_TICKS};
use stride_firmware::transfers::Immediate;
use stride_host::stream::decode_all;
use stride_sim::bus::{DeviceId, Fault, FaultScript, SimChipSelect, SimDelay, SimSpiBus};
use stride_sim::Scenario;
use stride_tests::sensor_run::{
    blocking, bus_for, run, run_async, run_with, sim_devices, InRounds, Rounds, SensorRun,
};

const FRAME_US: u64 = 1_000_000 / 240;

fn scenario(seconds: f64) -> Scenario {
    // 1 s standing (calibrated over 0.5–0.75 s), then walking.
    Scenario::walk_after(1.0, seconds, 11)
}

struct Decoded {
    frames: Vec<SegmentFrame>,
    statuses: Vec<Status>,
}

fn decode(stream: &[u8]) -> Decoded {
    let (d, stats, pending) = decode_all(stream);
    assert_eq!((stats.lost, stats.corrupt, pending), (0, 0, 0));
    Decoded {
        frames: d.frames,
        statuses: d.statuses,
    }
}

fn failed(f: &SegmentFrame, i: usize) -> bool {
    f.sensors[i].has(SensorStatus::FAILED)
}

/// Every node other than `faulty` has the same segment data and status in every frame.
fn others_unaffected(clean: &Decoded, faulty_run: &Decoded, faulty: &[usize]) {
    assert_eq!(clean.frames.len(), faulty_run.frames.len());
    for (a, b) in clean.frames.iter().zip(&faulty_run.frames) {
        assert_eq!(a.t, b.t);
        for i in (0..SEGMENT_COUNT).filter(|i| !faulty.contains(i)) {
            assert_eq!(a.segments[i], b.segments[i], "segment {i} at {:?}", a.t);
            assert_eq!(a.sensors[i], b.sensors[i], "sensor {i} status at {:?}", a.t);
        }
    }
}

fn clean(seconds: f64) -> (SensorRun<Blocking<stride_sim::bus::SimDevice>>, Decoded) {
    let r = run(&scenario(seconds), FaultScript::new());
    let d = decode(&r.stream);
    (r, d)
}

#[test]
fn a_clean_walk_reads_every_node_every_millisecond() {
    let s = scenario(3.0);
    let (r, d) = clean(3.0);
    let sampler = r.app.sampler();
    for i in 0..SEGMENT_COUNT {
        let n = sampler.node(i).copied().unwrap_or_else(|| unreachable!());
        assert_eq!(n.phase, Phase::Running, "node {i}");
        assert_eq!(
            (n.bus_errors, n.faults(), n.reinits, n.dropped),
            (0, 0, 0, 0),
            "node {i}"
        );
        assert!(n.mag_ok);
        // From the gyro's 30 ms start-up on, one sample per tick.
        let ticks = (3_000_000 - r.first_tick_us) / 1000 + 1;
        assert!(
            u64::from(n.samples) + 35 >= ticks && u64::from(n.samples) <= ticks,
            "{i}: {} of {ticks}",
            n.samples
        );
        assert!(
            n.clock_ppm.is_some_and(|p| p.abs() <= 1000),
            "{i}: {:?}",
            n.clock_ppm
        );
    }
    assert_eq!(
        r.bus.borrow().injected(),
        &[Default::default(); SEGMENT_COUNT]
    );
    assert_eq!(r.bus.borrow().contention(), 0);
    // 17 IMU reads per tick; a magnetometer poll from 9 ms after each reading, 2 more per
    // reading (100 Hz).
    let ticks = r.watchdog.feeds;
    let tx = r.bus.borrow().transactions();
    assert!(
        tx >= ticks * 17 * 12 / 10 && tx <= ticks * 17 * 14 / 10 + 2000,
        "{tx} for {ticks} ticks"
    );
    // Frames from the first sample on; all sensors fresh and none failed once running.
    assert!(d.frames.len() >= 700, "{} frames", d.frames.len());
    for f in d.frames.iter().filter(|f| f.t.micros > 100_000) {
        for i in 0..SEGMENT_COUNT {
            assert!(
                f.sensors[i].has(SensorStatus::FRESH) && !failed(f, i),
                "{i} at {:?}",
                f.t
            );
        }
    }
    let last = d.statuses.last().cloned().unwrap_or_default();
    assert_eq!(
        (last.bus_errors, last.sensor_faults, last.sensor_reinits),
        ([0; 17], [0; 17], [0; 17])
    );
    // Same scenario, same bytes.
    assert_eq!(run(&s, FaultScript::new()).stream, r.stream);
}

#[test]
fn samples_are_the_virtual_imus_counts_of_the_tick() {
    // The sampler alone: each node's sample at tick t is the virtual IMU's reading of the
    // millisecond in which the part took it (t − 1 ms, t].
    let s = scenario(0.3);
    let bus = bus_for(&s, FaultScript::new());
    let mut sampler = Sampler::new(blocking(sim_devices(&bus)));
    sampler.boot(
        &mut SimDelay::new(&bus),
        || bus.borrow().now_ns() / 1000,
        &mut Immediate,
    );
    let mut imus = s.imus();
    let truth: Vec<_> = (0..=300).map(|k| imus.sample(k).0).collect();
    let mut checked = 0;
    let mut mags = 0;
    for ms in 12..=300u64 {
        bus.borrow_mut().advance_to(ms * 1_000_000);
        let set = sampler.tick(stride_core::time::Instant::from_millis(ms), &mut Immediate);
        for i in 0..SEGMENT_COUNT {
            let Some(raw) = set.get(i) else { continue };
            let ok = [ms, ms - 1].iter().any(|&k| {
                truth[k as usize].raw[i].acc == raw.acc && truth[k as usize].raw[i].gyr == raw.gyr
            });
            assert!(ok, "node {i} at {ms} ms");
            if let Some(m) = raw.mag {
                // The newest 100 Hz field measured (8 ms measurement) before this tick.
                let k = (ms - 8) / 10 * 10;
                assert!(
                    truth[k as usize].raw[i].mag == Some(m)
                        || truth[k as usize - 10].raw[i].mag == Some(m)
                );
                mags += 1;
            }
            checked += 1;
        }
    }
    assert!(checked > 17 * 250, "{checked}");
    assert!(mags >= 17 * 25, "{mags}");
}

#[test]
fn an_embedded_hal_bus_pair_of_buses_gives_the_same_bytes() {
    // Nodes 0–8 on one SPI bus, 9–16 on another, each part behind its chip select.
    let s = scenario(1.2);
    let bus = bus_for(&s, FaultScript::new());
    let spi_a = Box::leak(Box::new(RefCell::new(SimSpiBus::new(&bus))));
    let spi_b = Box::leak(Box::new(RefCell::new(SimSpiBus::new(&bus))));
    let dev = |i: usize, id: DeviceId| {
        let spi: &RefCell<SimSpiBus> = if i < 9 { spi_a } else { spi_b };
        embedded_hal_bus::spi::RefCellDevice::new(
            spi,
            SimChipSelect::new(&bus, id),
            SimDelay::new(&bus),
        )
        .unwrap_or_else(|_| unreachable!())
    };
    let devices = core::array::from_fn(|i| (dev(i, DeviceId::imu(i)), dev(i, DeviceId::mag(i))));
    let on_buses = run_with(&s, bus.clone(), devices);
    assert_eq!(on_buses.stream, run(&s, FaultScript::new()).stream);
    assert_eq!(bus.borrow().contention(), 0);
}

#[test]
fn node_7_absent_at_boot_is_failed_in_every_frame_and_the_others_go_on() {
    let (_, reference) = clean(2.0);
    let r = run(&scenario(2.0), FaultScript::new().at(0, 7, Fault::Absent));
    let d = decode(&r.stream);
    assert!(d
        .frames
        .iter()
        .all(|f| failed(f, 7) && !f.sensors[7].has(SensorStatus::FRESH)));
    others_unaffected(&reference, &d, &[7]);
    let n = r
        .app
        .sampler()
        .node(7)
        .copied()
        .unwrap_or_else(|| unreachable!());
    assert_eq!(u32::from(n.lost), r.bus.borrow().injected()[7].absent);
    assert_eq!((n.faults(), n.reinits, n.samples), (1, 0, 0));
    assert!(matches!(n.phase, Phase::Lost { .. }));
    let last = d.statuses.last().cloned().unwrap_or_default();
    assert_eq!((last.sensor_faults[7], last.sensor_reinits[7]), (1, 0));
}

#[test]
fn node_3_unplugged_at_3_s_is_back_within_100_ms_of_the_replug_at_6_s() {
    let seconds = 7.0;
    let (_, reference) = clean(seconds);
    let script = FaultScript::new()
        .at(3_000_000, 3, Fault::Unplug)
        .at(6_000_000, 3, Fault::Replug);
    let r = run(&scenario(seconds), script);
    let d = decode(&r.stream);
    others_unaffected(&reference, &d, &[3]);
    // Failed from the frame after the silence is noticed until it delivers again.
    let detect_us = 3_000_000 + u64::from(SILENT_TICKS) * 1000;
    let first_failed = d
        .frames
        .iter()
        .find(|f| f.t.micros > 100_000 && failed(f, 3))
        .map(|f| f.t.micros);
    assert!(
        first_failed.is_some_and(|t| t > 3_000_000 && t <= detect_us + FRAME_US),
        "{first_failed:?}"
    );
    let back = d
        .frames
        .iter()
        .filter(|f| f.t.micros > 6_000_000)
        .find(|f| !failed(f, 3) && f.sensors[3].has(SensorStatus::FRESH))
        .map(|f| f.t.micros);
    assert!(back.is_some_and(|t| t <= 6_100_000), "back at {back:?}");
    let gap = d
        .frames
        .iter()
        .filter(|f| f.t.micros > detect_us + FRAME_US && f.t.micros < 6_000_000);
    assert!(gap.clone().count() > 600 && gap.clone().all(|f| failed(f, 3)));
    let injected = r.bus.borrow().injected()[3];
    let n = r
        .app
        .sampler()
        .node(3)
        .copied()
        .unwrap_or_else(|| unreachable!());
    assert_eq!(
        (u32::from(n.lost), u32::from(n.reinits)),
        (injected.unplugs, injected.replugs)
    );
    assert_eq!((n.bus_errors, n.faults(), n.phase), (0, 1, Phase::Running));
    let last = d.statuses.last().cloned().unwrap_or_default();
    assert_eq!((last.sensor_faults[3], last.sensor_reinits[3]), (1, 1));
}

#[test]
fn bus_error_bursts_are_counted_exactly_and_a_long_one_restarts_the_node() {
    let seconds = 3.0;
    let (_, reference) = clean(seconds);
    let script = FaultScript::new()
        .at(1_200_000, 5, Fault::BusErrors(1))
        .at(1_500_000, 5, Fault::BusErrors(2))
        .at(2_000_000, 5, Fault::BusErrors(6))
        .at(2_500_000, 12, Fault::BusErrors(2));
    let r = run(&scenario(seconds), script);
    let d = decode(&r.stream);
    others_unaffected(&reference, &d, &[5, 12]);
    let injected = r.bus.borrow().injected().map(|c| c.bus_errors);
    assert_eq!((injected[5], injected[12]), (9, 2));
    let n5 = r
        .app
        .sampler()
        .node(5)
        .copied()
        .unwrap_or_else(|| unreachable!());
    let n12 = r
        .app
        .sampler()
        .node(12)
        .copied()
        .unwrap_or_else(|| unreachable!());
    assert_eq!(u32::from(n5.bus_errors), injected[5]);
    assert_eq!(u32::from(n12.bus_errors), injected[12]);
    // Only the burst of 6 is a streak of 3: one loss, one re-init.
    assert_eq!((n5.lost, n5.reinits, n5.phase), (1, 1, Phase::Running));
    assert_eq!((n12.lost, n12.reinits), (0, 0));
    let last = d.statuses.last().cloned().unwrap_or_default();
    assert_eq!((last.bus_errors[5], last.bus_errors[12]), (9, 2));
}

#[test]
fn a_sensor_clock_half_a_percent_fast_is_measured_and_aligned() {
    let seconds = 5.0;
    let (_, reference) = clean(seconds);
    let r = run(
        &scenario(seconds),
        FaultScript::new().at(0, 11, Fault::ClockError { ppm: 5000 }),
    );
    let d = decode(&r.stream);
    others_unaffected(&reference, &d, &[11]);
    let n = r
        .app
        .sampler()
        .node(11)
        .copied()
        .unwrap_or_else(|| unreachable!());
    assert_eq!((n.bus_errors, n.faults(), n.phase), (0, 0, Phase::Running));
    let ppm = n.clock_ppm.unwrap_or(0);
    assert!((ppm - 5000).abs() <= 300, "estimated {ppm} ppm");
    // 1005 samples per hub second for 1000 ticks: one surplus sample every 200.
    let running_s = (seconds * 1e6 - r.first_tick_us as f64 - 30_000.0) / 1e6;
    let expected = running_s * 5.0;
    assert!(
        (f64::from(n.dropped) - expected).abs() <= 2.0,
        "{} dropped, {expected:.1} expected",
        n.dropped
    );
    assert!(d
        .frames
        .iter()
        .filter(|f| f.t.micros > 100_000)
        .all(|f| f.sensors[11].has(SensorStatus::FRESH) && !failed(f, 11)));
}

#[test]
fn overflow_stuck_bit_flips_wrong_part_and_dropout_are_each_counted_once() {
    let seconds = 3.0;
    let (_, reference) = clean(seconds);
    let script = FaultScript::new()
        .at(0, 8, Fault::WrongWhoAmI(0x6F))
        .at(1_500_000, 6, Fault::BitFlip { byte: 0, bit: 7 })
        .at(1_800_000, 6, Fault::BitFlip { byte: 14, bit: 2 })
        .at(2_000_000, 2, Fault::FifoOverflow)
        .at(2_400_000, 2, Fault::FifoOverflow)
        .at(
            2_000_000,
            4,
            Fault::Stuck {
                duration_us: 300_000,
            },
        )
        .at(
            2_000_000,
            9,
            Fault::Dropout {
                duration_us: 50_000,
            },
        );
    let r = run(&scenario(seconds), script);
    let d = decode(&r.stream);
    others_unaffected(&reference, &d, &[2, 4, 6, 8, 9]);
    let inj = *r.bus.borrow().injected();
    let node = |i: usize| {
        r.app
            .sampler()
            .node(i)
            .copied()
            .unwrap_or_else(|| unreachable!())
    };
    assert_eq!(u32::from(node(8).wrong_part), inj[8].wrong_id);
    assert_eq!((node(8).faults(), node(8).samples), (1, 0));
    assert!(d.frames.iter().all(|f| failed(f, 8)));
    assert_eq!(u32::from(node(6).corrupt), inj[6].bit_flips);
    assert_eq!(inj[6].bit_flips, 2);
    assert_eq!((node(6).faults(), node(6).reinits), (2, 0));
    assert_eq!(u32::from(node(2).overflows), inj[2].overflows);
    assert_eq!((inj[2].overflows, node(2).faults()), (2, 2));
    assert_eq!(u32::from(node(4).stuck), inj[4].stuck);
    assert_eq!(
        (node(4).faults(), node(4).reinits, node(4).phase),
        (1, 1, Phase::Running)
    );
    assert_eq!(u32::from(node(9).lost), inj[9].dropouts);
    assert_eq!(
        (node(9).faults(), node(9).reinits, node(9).phase),
        (1, 1, Phase::Running)
    );
    // Stuck: flagged after 100 identical samples, back well before the fault would have ended.
    let stuck_failed = d
        .frames
        .iter()
        .find(|f| f.t.micros > 100_000 && failed(f, 4))
        .map(|f| f.t.micros);
    assert!(
        stuck_failed.is_some_and(|t| (2_100_000..=2_100_000 + 2 * FRAME_US).contains(&t)),
        "{stuck_failed:?}"
    );
    let last = d.statuses.last().cloned().unwrap_or_default();
    for i in 0..SEGMENT_COUNT {
        assert_eq!(
            last.sensor_faults[i],
            node(i).faults(),
            "status faults of {i}"
        );
        assert_eq!(
            last.sensor_reinits[i],
            node(i).reinits,
            "status reinits of {i}"
        );
        assert_eq!(last.bus_errors[i], 0);
    }
}

#[test]
fn nodes_read_in_rounds_give_the_bytes_of_one_node_after_the_other() {
    // As on the QEMU board: every node's next transfer waits for the round, and a round carries
    // them all. Each node's transfers keep their order, so the hub's bytes, the faults the bus
    // applied and the transfers it saw are those of the nodes read one after the other — with
    // faults of every kind in flight.
    let s = scenario(3.0);
    let script = FaultScript::new()
        .at(0, 7, Fault::Absent)
        .at(0, 8, Fault::WrongWhoAmI(0x6F))
        .at(0, 11, Fault::ClockError { ppm: 5000 })
        .at(1_200_000, 5, Fault::BusErrors(2))
        .at(1_500_000, 5, Fault::BusErrors(6))
        .at(1_500_000, 6, Fault::BitFlip { byte: 0, bit: 7 })
        .at(1_600_000, 3, Fault::Unplug)
        .at(2_000_000, 2, Fault::FifoOverflow)
        .at(
            2_000_000,
            9,
            Fault::Dropout {
                duration_us: 50_000,
            },
        )
        .at(2_400_000, 3, Fault::Replug);
    let sequential = run(&s, script.clone());
    let bus = bus_for(&s, script);
    let rounds = Rounds::default();
    let devices = sim_devices(&bus)
        .map(|(imu, mag)| (InRounds::new(&rounds, imu), InRounds::new(&rounds, mag)));
    let in_rounds = run_async(&s, bus.clone(), devices, &mut &rounds);
    assert_eq!(in_rounds.stream.len(), sequential.stream.len());
    assert!(
        in_rounds.stream == sequential.stream,
        "the hub's bytes differ"
    );
    assert_eq!(bus.borrow().injected(), sequential.bus.borrow().injected());
    let transactions = bus.borrow().transactions();
    assert_eq!(transactions, sequential.bus.borrow().transactions());
    // A round carries many nodes' transfers (boot probes one node at a time).
    let rounds = rounds.count.get();
    assert!(
        rounds * 5 < transactions,
        "{rounds} rounds for {transactions} transfers"
    );
}
