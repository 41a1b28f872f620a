//! The user tables of a chunk (reference/src/maps.rs) for the device: every
//! distinct table (by address: tables are interned) once in one f32 buffer,
//! each model's `pt.motor_table`, `pt.fuel_table` and `pt.soc_table` set to
//! where its tables lie (shaders/powertrain.wgsl reads them). Per variant the
//! device holds only these descriptors (10 words); a table costs its size once
//! per chunk however many variants use it.

use diffsweep_reference::maps::{pack_map, pack_soc_table, ComponentMaps, Map2, SocTable};

use super::layout;

/// Packs distinct tables once, remembering each one's offset.
#[derive(Default)]
struct Packer {
    words: Vec<f32>,
    seen: Vec<(*const (), u32)>,
}

impl Packer {
    fn offset_of(&mut self, key: *const (), pack: impl FnOnce() -> Vec<f32>) -> u32 {
        if let Some(e) = self.seen.iter().find(|e| e.0 == key) {
            return e.1;
        }
        let offset = u32::try_from(self.words.len()).expect("a chunk's tables fit u32 offsets");
        self.words.extend(pack());
        self.seen.push((key, offset));
        offset
    }

    fn map(&mut self, m: &'static Map2) -> [u32; 3] {
        let key = m as *const Map2 as *const ();
        let offset = self.offset_of(key, || pack_map(m));
        [offset, m.torque.len() as u32, m.speed.len() as u32]
    }

    fn soc(&mut self, t: &'static SocTable) -> [u32; 4] {
        let key = t as *const SocTable as *const ();
        let offset = self.offset_of(key, || pack_soc_table(t));
        [
            offset,
            t.soc.len() as u32,
            u32::from(t.ocv.is_some()),
            u32::from(t.resistance.is_some()),
        ]
    }
}

/// Set the table descriptors of a chunk's models (`maps[i]` belongs to
/// `models[i]`) and return the chunk's table buffer (empty without tables).
pub fn chunk_tables(models: &mut [layout::Model], maps: &[ComponentMaps]) -> Vec<f32> {
    let mut p = Packer::default();
    for (m, t) in models.iter_mut().zip(maps) {
        if let Some(map) = t.motor {
            m.pt.motor_table = p.map(map);
        }
        if let Some(map) = t.fuel {
            m.pt.fuel_table = p.map(map);
        }
        if let Some(soc) = t.battery {
            m.pt.soc_table = p.soc(soc);
        }
    }
    p.words
}

/// The first variant whose tables the device cannot run (an axis longer
/// than `maps::MAX_AXIS_POINTS`), as an error for `--backend gpu`: the
/// backend is unavailable for this sweep (exit 2), nothing is simulated.
pub fn check_limits(variants: &[diffsweep_reference::Variant]) -> anyhow::Result<()> {
    let mut checked: Vec<ComponentMaps> = Vec::new();
    for v in variants {
        let maps = v.params.maps;
        if checked.contains(&maps) {
            continue;
        }
        if let Some(e) = maps.gpu_limit_error() {
            return Err(crate::backend::BackendUnavailable(e).into());
        }
        checked.push(maps);
    }
    Ok(())
}
