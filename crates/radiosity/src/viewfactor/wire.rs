//! Facets and their form-factor settings as bytes, to move them between processes (a Dask
//! client and its workers) bit for bit: a JSON header (names, groups, the pieces' vertex counts,
//! the settings, with the quadrature as its bits) and the coordinates as little-endian f64.

use super::Facets;
use crate::error::{Error, Result};
use crate::names::Named;
use crate::scene::{FormFactorMethod, FormFactorSettings, Visibility};
use glam::DVec3;

const MAGIC: &[u8; 8] = b"RVFFACE1";

#[derive(serde::Serialize, serde::Deserialize)]
struct Header {
    names: Vec<String>,
    group: Vec<u32>,
    groups: Vec<String>,
    warnings: Vec<String>,
    /// Which facets are back sides ([`Facets::back`]; empty: none).
    #[serde(default)]
    back: Vec<bool>,
    #[serde(default)]
    obstructions: usize,
    /// Vertex count of each piece of each facet.
    pieces: Vec<Vec<u32>>,
    method: String,
    visibility_rays: u32,
    visibility: String,
    obstruction: bool,
    hemicube_resolution: u32,
    hemicube_rotate: bool,
    hemisphere_rays: u32,
    monte_carlo_samples: u32,
    quadrature_bits: u64,
    seed: u64,
}

/// `facets` and `settings` as bytes for [`decode`].
pub fn encode(facets: &Facets, settings: &FormFactorSettings) -> Vec<u8> {
    let s = settings;
    let header = Header {
        names: facets.names.clone(),
        group: facets.group.clone(),
        groups: facets.groups.clone(),
        warnings: facets.warnings.clone(),
        back: facets.back.clone(),
        obstructions: facets.obstructions,
        pieces: facets
            .pieces
            .iter()
            .map(|p| p.iter().map(|v| v.len() as u32).collect())
            .collect(),
        method: s.method.as_str().into(),
        visibility_rays: s.visibility_rays,
        visibility: s.visibility.as_str().into(),
        obstruction: s.obstruction,
        hemicube_resolution: s.hemicube_resolution,
        hemicube_rotate: s.hemicube_rotate,
        hemisphere_rays: s.hemisphere_rays,
        monte_carlo_samples: s.monte_carlo_samples,
        quadrature_bits: s.quadrature.to_bits(),
        seed: s.seed,
    };
    let json = serde_json::to_vec(&header).expect("plain data serializes");
    let mut out = MAGIC.to_vec();
    out.extend_from_slice(&(json.len() as u64).to_le_bytes());
    out.extend_from_slice(&json);
    for v in facets.pieces.iter().flatten().flatten() {
        for x in [v.x, v.y, v.z] {
            out.extend_from_slice(&x.to_le_bytes());
        }
    }
    out
}

/// What [`encode`] wrote, checked whole.
pub fn decode(bytes: &[u8]) -> Result<(Facets, FormFactorSettings)> {
    let bad = |what: &str| Error::Invalid {
        message: format!("the facets' bytes are damaged ({what})"),
        hint: "pass facets made by this version of radiosity, unchanged".into(),
    };
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return Err(bad("no header"));
    }
    let len = u64::from_le_bytes(bytes[8..16].try_into().expect("8 bytes")) as usize;
    let json = bytes
        .get(16..16usize.saturating_add(len))
        .ok_or_else(|| bad("short header"))?;
    let h: Header = serde_json::from_slice(json).map_err(|_| bad("header"))?;
    let n = h.names.len();
    if h.group.len() != n || h.pieces.len() != n || h.group.iter().any(|&g| g as usize >= h.groups.len()) {
        return Err(bad("names, groups and facets disagree"));
    }
    let coordinates = &bytes[16 + len..];
    let vertices: u64 = h.pieces.iter().flatten().map(|&k| k as u64).sum();
    if coordinates.len() as u64 != vertices * 24 {
        return Err(bad("coordinates"));
    }
    let mut xs = coordinates
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")));
    let mut next = || {
        DVec3::new(
            xs.next().unwrap_or(0.0),
            xs.next().unwrap_or(0.0),
            xs.next().unwrap_or(0.0),
        )
    };
    let pieces = h
        .pieces
        .iter()
        .map(|p| p.iter().map(|&k| (0..k).map(|_| next()).collect()).collect())
        .collect();
    let method = FormFactorMethod::from_name(&h.method).ok_or_else(|| bad("method"))?;
    let settings = FormFactorSettings {
        method,
        visibility_rays: h.visibility_rays,
        visibility: Visibility::from_name(&h.visibility).ok_or_else(|| bad("visibility"))?,
        obstruction: h.obstruction,
        hemicube_resolution: h.hemicube_resolution,
        hemicube_rotate: h.hemicube_rotate,
        hemisphere_rays: h.hemisphere_rays,
        monte_carlo_samples: h.monte_carlo_samples,
        quadrature: f64::from_bits(h.quadrature_bits),
        seed: h.seed,
    };
    let facets = Facets {
        pieces,
        obstructions: h.obstructions.min(h.names.len()),
        names: h.names,
        group: h.group,
        groups: h.groups,
        warnings: h.warnings,
        back: h.back,
    };
    facets.check_sides().map_err(|_| bad("back sides"))?;
    Ok((facets, settings))
}
