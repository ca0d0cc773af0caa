//! The recorder's per-cycle path allocates nothing on the loop's thread, where it encodes
//! every message, the 3-D ones included, in both profiles (counting global allocator, per
//! thread; the `mcap-io` thread, which only writes the file, is not counted); the live publisher's
//! allocates only what iceoryx2 0.10 allocates per loan (one small block), and neither blocks
//! with a subscriber that never reads.

use firmware::StateRecord;
use sim::experiments::CycleObserver;
use sim::scenario::Scenario;

#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

/// Cycles before the counted ones (≈ 2.4 s of 4.9 ms cycles: a few chunks, a segment handed
/// to the `mcap-io` thread).
const WARM_UP: u32 = 500;

fn allocations(f: impl FnOnce()) -> usize {
    testkit::alloc::count(f).1
}

/// The 1 000 counted cycles after the warm-up: 4.9 ms apart, the joints moving and a force on
/// every axis (the transforms and force arrows change every time they are written).
fn counted_cycles(rec: &mut sim::outputs::record::Recorder, r: &mut StateRecord) {
    for n in WARM_UP..WARM_UP + 1000 {
        r.time_s = f64::from(n) * 0.0049;
        r.cycle = u64::from(n);
        r.q_rad = [0.001 * f64::from(n); 5];
        r.force_n = [1.0, 2.0, f64::from(n) * 0.01, 0.0];
        rec.cycle(r, 1.0);
    }
}

#[test]
fn recorder_cycles_do_not_allocate_publisher_only_iceoryx2s_loan() {
    let sc = Scenario::load("fig5_2").unwrap();
    let dir = std::env::temp_dir().join(format!("sim-alloc-live-{}", std::process::id()));
    let mut rec =
        sim::outputs::record::Recorder::start(&dir.join("run.mcap"), &sc, 1, Default::default())
            .unwrap();
    let service = format!("irb6/test-alloc/{}", std::process::id());
    let mut live = sim::live::LivePublisher::new(&service).unwrap();
    // a subscriber that never reads (stalled): the publisher must still not allocate or block
    let _stalled = sim::live::LiveSubscriber::new(&service).unwrap();
    rec.begin_variant(0, &sc.variants[0]);
    live.begin_variant(0, &sc.variants[0]);
    let mut r = StateRecord::default();
    // warm-up: first loans; the first chunks, whose buffers grow to their room once; the
    // first scene; and the contact-made log line (a log line is a formatted string: events
    // allocate, and are rare)
    for n in 0..WARM_UP {
        r.time_s = f64::from(n) * 0.0049;
        rec.cycle(&r, 1.0);
        live.cycle(&r, 1.0);
    }
    let n_rec = allocations(|| counted_cycles(&mut rec, &mut r));
    let n_live = allocations(|| {
        for n in WARM_UP + 1000..WARM_UP + 2000 {
            r.time_s = f64::from(n) * 0.0049;
            r.cycle = n as u64;
            live.cycle(&r, 1.0);
        }
    });
    assert_eq!(n_rec, 0, "recorder allocations in 1000 cycles");
    // iceoryx2 0.10's `Publisher::loan_uninit` itself allocates one small shared state per
    // sample (upstream; `send_copy` goes through it too): pinned so a change shows up
    assert!(
        n_live <= 1000,
        "publisher allocations in 1000 cycles: {n_live}"
    );
    assert_eq!(
        live.stats().published,
        u64::from(WARM_UP) + 1000,
        "{}",
        live.stats()
    );
    rec.end_variant(0, Ok(WARM_UP as usize + 1000));
    let stats = rec.finish().unwrap();
    assert_eq!(stats.state_messages, u64::from(WARM_UP) + 1000);
    std::fs::remove_dir_all(&dir).ok();
}

/// 1 000 firmware cycles (4.9 ms: the transforms every 7th) of the `ros2` profile's recorder
/// allocate nothing on the loop's thread.
#[test]
fn ros2_recorder_cycles_do_not_allocate() {
    let sc = Scenario::load("fig5_5").unwrap();
    let dir = std::env::temp_dir().join(format!("sim-alloc-ros2-{}", std::process::id()));
    let cfg = sim::outputs::record::RecordConfig {
        profile: sim::outputs::record::Profile::Ros2,
        ..Default::default()
    };
    let mut rec =
        sim::outputs::record::Recorder::start(&dir.join("run.mcap"), &sc, 1, cfg).unwrap();
    rec.begin_variant(0, &sc.variants[0]);
    let mut r = StateRecord::default();
    for n in 0..WARM_UP {
        r.time_s = f64::from(n) * 0.0049;
        rec.cycle(&r, 1.0);
    }
    let n_rec = allocations(|| counted_cycles(&mut rec, &mut r));
    assert_eq!(n_rec, 0, "ros2 recorder allocations in 1000 cycles");
    rec.end_variant(0, Ok(WARM_UP as usize + 1000));
    let stats = rec.finish().unwrap();
    assert_eq!(stats.state_messages, u64::from(WARM_UP) + 1000);
    assert!(stats.transform_messages >= 1000 / 7, "{stats:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn polling_the_command_server_without_requests_does_not_allocate() {
    let service = format!("irb6/test-alloc-cmd/{}/cmd", std::process::id());
    let mut server = sim::live::CommandServer::new(&service).unwrap();
    let mut fw = firmware::Firmware::new(firmware::FirmwareConfig::thesis_5_1()).unwrap();
    let r = StateRecord::default();
    let mut ev = sim::command::CommandEvents::default();
    server.between_cycles(&mut fw, &r, &mut ev); // warm-up (limits cached)
    let n = allocations(|| {
        for _ in 0..1000 {
            server.cycle(&r, 0.0);
            server.between_cycles(&mut fw, &r, &mut ev);
        }
    });
    assert!(ev.is_empty());
    assert_eq!(n, 0, "command-server allocations in 1000 idle polls");
}
