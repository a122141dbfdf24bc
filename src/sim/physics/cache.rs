//! The physics record of a configuration, simulated once per process (and the object's
//! collider, decomposed once per object: [`object_body_cached`]): tracker runs,
//! conditions (noise, bias, tactile layout, tracker settings) and repeated simulations that
//! share a hand, an object, a scenario, the physics settings, the timing and the run seed
//! share its record instead of simulating it again.
//!
//! The key is a digest (64-bit FNV-1a, stable across builds) of everything the simulation
//! reads: the hand's joints and link meshes, the object mesh, the scenario, the physics
//! settings, the placement overrides, the run length and rate, and the run seed. What the
//! record does not depend on (tactile sensors and threshold, measurement noise, the tracker)
//! is not in the key. Rapier's default solver is deterministic on one machine and build, so
//! a cached record equals a fresh one.

use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

use super::config::PhysicsConfig;
use super::object_body::ObjectBody;
use super::record::PhysicsRecord;
use crate::hand::HandModel;
use crate::object::ObjectModel;
use crate::sim::config::SimConfig;
use crate::Result;

/// A digest of a byte stream.
struct Digest(u64);

impl Digest {
    fn new() -> Self {
        Digest(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= u64::from(*b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn floats(&mut self, values: impl IntoIterator<Item = f32>) {
        for v in values {
            self.bytes(&v.to_bits().to_le_bytes());
        }
    }

    fn text(&mut self, text: &str) {
        self.bytes(&(text.len() as u64).to_le_bytes());
        self.bytes(text.as_bytes());
    }
}

/// The cache key of the physics record of run `seed` of `config` with `hand` and `object`.
pub fn record_key(hand: &HandModel, object: &ObjectModel, config: &SimConfig, seed: u64) -> String {
    let mut d = Digest::new();
    d.text(env!("CARGO_PKG_VERSION"));
    for joint in &hand.joints {
        d.text(&joint.name);
        d.text(&format!("{:?}{:?}", joint.kind, joint.mimic));
        d.floats([joint.lower, joint.upper, joint.effort.unwrap_or(-1.0)]);
        d.floats(joint.axis.to_array());
        d.floats(joint.origin.rotation.to_array());
        d.floats(joint.origin.translation.to_array());
        d.bytes(&(joint.parent as u64).to_le_bytes());
        d.bytes(&(joint.child as u64).to_le_bytes());
    }
    for link in &hand.links {
        d.text(&link.name);
        if let Some(g) = &link.geometry {
            d.floats(g.mesh.positions.iter().flat_map(|p| p.to_array()));
        }
    }
    d.floats(object.mesh.positions.iter().flat_map(|p| p.to_array()));
    for t in &object.mesh.triangles {
        for i in t {
            d.bytes(&i.to_le_bytes());
        }
    }
    d.text(config.scenario.name());
    d.text(&serde_json::to_string(&config.physics).unwrap_or_default());
    d.text(&serde_json::to_string(&config.placement).unwrap_or_default());
    d.floats([config.seconds, config.rate_hz]);
    d.bytes(&seed.to_le_bytes());
    format!("{:016x}", d.0)
}

/// The object's collider and mass (a V-HACD decomposition takes seconds), built once per
/// object mesh and the settings it reads (density, mass, decomposition resolution) in the
/// process.
pub fn object_body_cached(object: &ObjectModel, config: &PhysicsConfig) -> Result<Arc<ObjectBody>> {
    static BODIES: OnceLock<Mutex<HashMap<String, Arc<ObjectBody>>>> = OnceLock::new();
    let mut d = Digest::new();
    d.floats(object.mesh.positions.iter().flat_map(|p| p.to_array()));
    for t in &object.mesh.triangles {
        for i in t {
            d.bytes(&i.to_le_bytes());
        }
    }
    d.floats([
        config.object_density,
        config.object_mass_kg.unwrap_or(-1.0),
        config.friction,
        config.table_friction,
        config.restitution,
    ]);
    d.bytes(&config.decomposition_resolution.to_le_bytes());
    d.text(&format!("{:?}", config.object_collider));
    let key = format!("{:016x}", d.0);
    let bodies = BODIES.get_or_init(Default::default);
    if let Some(body) = bodies.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
        return Ok(body.clone());
    }
    let body = Arc::new(ObjectBody::new(object, config)?);
    bodies
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(key, body.clone());
    Ok(body)
}

/// Records by key, shared by every simulation of the process.
#[derive(Default)]
pub struct TruthCache {
    records: Mutex<HashMap<String, Arc<OnceLock<PhysicsRecord>>>>,
}

impl TruthCache {
    /// The process-wide cache.
    pub fn global() -> &'static TruthCache {
        static CACHE: OnceLock<TruthCache> = OnceLock::new();
        CACHE.get_or_init(TruthCache::default)
    }

    /// The record under `key`, simulated by `simulate` the first time it is asked for (two
    /// threads asking for a new key at once may both simulate it: the first record is kept,
    /// and the two are equal; an error is not cached).
    pub fn get_or_simulate(
        &self,
        key: &str,
        simulate: impl FnOnce() -> Result<PhysicsRecord>,
    ) -> Result<PhysicsRecord> {
        let slot = {
            let mut records = self.records.lock().unwrap_or_else(|e| e.into_inner());
            records.entry(key.to_string()).or_default().clone()
        };
        if let Some(record) = slot.get() {
            return Ok(record.clone());
        }
        let record = simulate()?;
        Ok(slot.get_or_init(|| record).clone())
    }

    /// Whether a record is cached under `key`.
    pub fn contains(&self, key: &str) -> bool {
        let records = self.records.lock().unwrap_or_else(|e| e.into_inner());
        records.get(key).is_some_and(|slot| slot.get().is_some())
    }
}
