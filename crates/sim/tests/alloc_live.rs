//! The recorder's per-cycle path allocates nothing on the loop's thread (counting global
//! allocator, per thread; the MCAP writer thread is not counted); the live publisher's
//! allocates only what iceoryx2 0.10 allocates per loan (one small block), and neither blocks
//! with a subscriber that never reads.

use firmware::StateRecord;
use sim::experiments::CycleObserver;
use sim::scenario::Scenario;

#[global_allocator]
static GLOBAL: testkit::alloc::Counting = testkit::alloc::Counting;

fn allocations(f: impl FnOnce()) -> usize {
    testkit::alloc::count(f).1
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
    // warm-up: first loans and the first queue entries
    for n in 0..64 {
        r.time_s = f64::from(n) * 0.0049;
        rec.cycle(&r, 0.0);
        live.cycle(&r, 0.0);
    }
    let n_rec = allocations(|| {
        for n in 64..1064 {
            r.time_s = f64::from(n) * 0.0049;
            r.cycle = n as u64;
            rec.cycle(&r, 1.0);
        }
    });
    let n_live = allocations(|| {
        for n in 1064..2064 {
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
    assert_eq!(live.stats().published, 1064, "{}", live.stats());
    rec.end_variant(0, Ok(1064));
    let stats = rec.finish().unwrap();
    assert_eq!(stats.state_messages, 1064);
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
