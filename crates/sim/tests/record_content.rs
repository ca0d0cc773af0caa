//! What a reader decodes from `run.mcap` is pinned: for one scenario of each kind (chapter-4
//! model, 1-DOF firmware, 3-axis firmware), recorded briefly, the messages per channel and a
//! digest of every message as a reader sees it (log time, publish time, sequence, and the
//! payload decoded with its channel's schema), and a digest of the raw payload bytes.
//!
//! The values were taken from the recorder before its cost was cut (issue 16, item 5:
//! uncompressed chunks instead of zstd, recycled batches, the joint-states message reused):
//! the chunks of the file changed, the messages did not. Re-pinned once since, for two
//! deliberate changes: the log time became experiment time (issue 16, item 6: in the 3-axis
//! scenarios every log time and the stamps inside the `foxglove.*` payloads moved by the
//! set-up time; the `irb6.State` and `irb6.Wrench` payloads are unchanged) and the log lines
//! changed (the time offset in the first line; contact z and fault bits as issue 15 logs them); and
//! `/robot_description` alone once more when the URDF gained inertias, shapes and materials
//! (issue 16, item 3). And once for the compact encoding (issue 16, item 5): proto3's
//! canonical form leaves out single values at their default, which changed the raw digests of
//! the `irb6.State` and `irb6.Wrench` channels and none of their decoded digests (what a
//! reader decodes is the same); a chapter-4 state message also leaves out the fields the
//! model has no counterpart for (`chapter4_model::ABSENT_FIELDS`), which changed the decoded
//! digest of the chapter-4 state channels alone. The state message's axis and force vectors
//! then became nested messages of named components (`x_mm.z`, `force_n.fz`; issue 16, item
//! 5): the raw digests of the state channels changed, and their decoded digests did not,
//! because the digest reads each vector back as the array it was ([`as_arrays`]: the values
//! a reader decodes are the same). A deliberate change of a message (a new
//! field, another encoding) changes these digests: re-pin them from the table the failing
//! test prints.

use std::collections::{BTreeMap, HashMap};

use serde_json::Value;
use sim::outputs::record::{
    ChunkCompression, RecordConfig, Recorder, STATE_SCHEMA_NAME, decode::decode_message,
    state_fields,
};
use sim::scenario::Scenario;

/// 64-bit FNV-1a.
struct Fnv(u64);

impl Fnv {
    const fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn add(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
}

/// Per topic: (messages, digest of the decoded messages, digest of the raw payloads).
type Table = BTreeMap<String, (u64, u64, u64)>;

fn record(name: &str, seconds: f64) -> Table {
    record_with(name, seconds, ChunkCompression::default()).0
}

/// The table of a recording with `compression`, and the compression its chunk records name.
fn record_with(name: &str, seconds: f64, compression: ChunkCompression) -> (Table, Vec<String>) {
    let mut sc = Scenario::load(name).unwrap();
    sc.duration_s = sc.duration_s.min(seconds);
    let dir = std::env::temp_dir().join(format!(
        "sim-content-{name}-{compression:?}-{}",
        std::process::id()
    ));
    let path = dir.join("run.mcap");
    let cfg = RecordConfig {
        compression,
        ..RecordConfig::default()
    };
    let mut rec = Recorder::start(&path, &sc, 1, cfg).unwrap();
    sim::experiments::run_observed(&sc, 1, &mut |_| {}, &mut rec).unwrap();
    rec.finish().unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    let mut cache = HashMap::new();
    let mut acc: BTreeMap<String, (u64, Fnv, Fnv)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&bytes).unwrap() {
        let m = m.unwrap();
        let mut decoded = decode_message(&mut cache, &m).unwrap();
        if m.channel
            .schema
            .as_ref()
            .is_some_and(|s| s.name == STATE_SCHEMA_NAME)
        {
            as_arrays(&mut decoded);
        }
        let e = acc
            .entry(m.channel.topic.clone())
            .or_insert_with(|| (0, Fnv::new(), Fnv::new()));
        e.0 += 1;
        e.1.add(&m.log_time.to_le_bytes());
        e.1.add(&m.publish_time.to_le_bytes());
        e.1.add(&m.sequence.to_le_bytes());
        e.1.add(serde_json::to_string(&decoded).unwrap().as_bytes());
        e.2.add(&m.data);
    }
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let names = summary
        .chunk_indexes
        .iter()
        .map(|c| c.compression.clone())
        .collect();
    let table = acc
        .into_iter()
        .map(|(k, (n, d, r))| (k, (n, d.0, r.0)))
        .collect();
    (table, names)
}

/// A decoded state message with each vector of named components (`{x, y, z}`,
/// `{fx, fy, fz, mz}`) replaced by the array of its components in order, and an absent
/// vector (a chapter-4 `rpy_rad`: `null`) by the empty array: the form the decoded digests
/// were pinned in.
fn as_arrays(state: &mut Value) {
    for f in state_fields() {
        let (Some(c), Some(v)) = (f.composite, state.get_mut(f.name)) else {
            continue;
        };
        let names = c.components;
        *v = match v {
            Value::Object(m) => Value::Array(names.iter().map(|k| m[*k].clone()).collect()),
            _ => Value::Array(Vec::new()),
        };
    }
}

#[test]
fn every_chunk_compression_holds_the_same_messages() {
    let (plain, names) = record_with("fig5_5", 1.0, ChunkCompression::None);
    assert!(
        !names.is_empty() && names.iter().all(String::is_empty),
        "{names:?}"
    );
    for c in [ChunkCompression::Lz4, ChunkCompression::Zstd] {
        let (t, names) = record_with("fig5_5", 1.0, c);
        assert!(names.iter().all(|n| n == c.name()), "{c:?}: {names:?}");
        assert_eq!(t, plain, "{c:?}");
    }
}

fn check(name: &str, seconds: f64, pinned: &[(&str, u64, u64, u64)]) {
    let got = record(name, seconds);
    let want: Table = pinned
        .iter()
        .map(|&(t, n, d, r)| (t.to_owned(), (n, d, r)))
        .collect();
    let table: String = got
        .iter()
        .map(|(t, (n, d, r))| format!("(\"{t}\", {n}, 0x{d:016x}, 0x{r:016x}),\n"))
        .collect();
    assert!(
        got == want,
        "{name}: the decoded messages changed; now:\n{table}"
    );
}

#[test]
fn chapter4_recording_decodes_to_the_pinned_messages() {
    check(
        "fig4_5",
        0.2,
        &[
            ("/irb6/v0/log", 2, 0x084ecb973262388c, 0xf4e28233b6cccd4b),
            (
                "/irb6/v0/state",
                1600,
                0xbfe3cbc115bdaaee,
                0x60384bc28ab9601b,
            ),
            (
                "/irb6/v0/wrench",
                1600,
                0x41286c0648bb8011,
                0xd1c5e497db50af25,
            ),
            ("/irb6/v1/log", 2, 0xd4af35cf81620da2, 0xd6bfdb219297527d),
            (
                "/irb6/v1/state",
                1600,
                0x5b075bf9a1053d2c,
                0x3fd5f5b60f22ae8f,
            ),
            (
                "/irb6/v1/wrench",
                1600,
                0x9108c5244ed43bb9,
                0xb33b074582463165,
            ),
            ("/irb6/v2/log", 2, 0x5c07768bd4703558, 0x9bcca14b5e5dad33),
            (
                "/irb6/v2/state",
                1600,
                0x021170e4dd627982,
                0x8bc8fff0fcf975f4,
            ),
            (
                "/irb6/v2/wrench",
                1600,
                0x32613a3439ee5699,
                0xb62bd4fa492c4f25,
            ),
        ],
    );
}

#[test]
fn one_dof_firmware_recording_decodes_to_the_pinned_messages() {
    check(
        "fig5_4",
        2.0,
        &[
            ("/irb6/v0/force", 59, 0x5e4c0dd656e27e08, 0x6f19dbfc5f1324bf),
            (
                "/irb6/v0/joints",
                408,
                0xfa97067a35fa957e,
                0x65b50adb5ad87b22,
            ),
            ("/irb6/v0/log", 2, 0xb4ccaf2d061a2797, 0x88a781731f013e64),
            ("/irb6/v0/scene", 2, 0x82fec437e9627686, 0x5fb852e02945d40a),
            (
                "/irb6/v0/state",
                408,
                0x90bf18ab4a858d2d,
                0xcc1647a7e7195367,
            ),
            ("/irb6/v0/tf", 59, 0xac56ad47dad63d0a, 0x5582fdf778bb0ba6),
            (
                "/irb6/v0/wrench",
                408,
                0xc4ae382483e87617,
                0xb837689b55258411,
            ),
            ("/irb6/v1/force", 59, 0x55339c4691317423, 0x0f7a3b015896b920),
            (
                "/irb6/v1/joints",
                408,
                0xbc4acb8fbc081f07,
                0xc9ea4b374584581b,
            ),
            ("/irb6/v1/log", 2, 0x2e0d36854332fa5d, 0x3626767e7b0929aa),
            ("/irb6/v1/scene", 2, 0x6cdac66317b3f4cc, 0xd14e6783f9bea8fc),
            (
                "/irb6/v1/state",
                408,
                0xba02d0e179921a57,
                0xe869d82b637a2408,
            ),
            ("/irb6/v1/tf", 59, 0x95e7ddec2dbbe58f, 0xcac6e824398f1afb),
            (
                "/irb6/v1/wrench",
                408,
                0x8d8936eb4066a05f,
                0xfed4d2e09bc5096e,
            ),
            (
                "/robot_description",
                1,
                0x7cd4a3ec3a06a06f,
                0x049ea2dce56c405f,
            ),
        ],
    );
}

#[test]
fn three_axis_firmware_recording_decodes_to_the_pinned_messages() {
    check(
        "fig5_5",
        1.0,
        &[
            ("/irb6/v0/force", 30, 0x73fb424802ea645e, 0x310ae2fb5f7326b6),
            (
                "/irb6/v0/joints",
                120,
                0x2225ba42b552a5ef,
                0xcaa9fb6c85b49e9e,
            ),
            ("/irb6/v0/log", 5, 0x5951085cd758ca89, 0xb35d4feadfb86650),
            ("/irb6/v0/scene", 1, 0x6290a05b049477bb, 0x4cc4506b9c2d3e30),
            (
                "/irb6/v0/state",
                120,
                0xfaf5168fb58fa299,
                0xcb79788814970921,
            ),
            ("/irb6/v0/tf", 30, 0xb718165f8057eda6, 0x4f8e32059b91954f),
            (
                "/irb6/v0/wrench",
                120,
                0x62668edef6b62aed,
                0x5ee01efb53afdd3d,
            ),
            (
                "/robot_description",
                1,
                0x7cd4a3ec3a06a06f,
                0x049ea2dce56c405f,
            ),
        ],
    );
}
