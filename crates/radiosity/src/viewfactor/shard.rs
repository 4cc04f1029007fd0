//! Shards: rows `START..END` of a facet view-factor matrix computed on their own, and their
//! merge into the whole matrix.
//!
//! A shard holds its rows' couplings G_ab = A_a F_ab, non-zeros only. The pair methods
//! (analytic, exact, Monte Carlo, differential) give a symmetric matrix: a shard of theirs
//! holds only each row's part on and right of the diagonal (b ≥ a), and the merge mirrors it, so
//! the shards together do the work of one run, not twice. The receiver-row methods (hemicube,
//! hemisphere) hold whole rows. A row depends on its index alone (random streams are keyed by
//! element indices), so the merge of any split is bit for bit the single run: the single run
//! is itself one shard of every row, merged.
//!
//! A shard carries what the merge checks: a hash of the facet geometry ([`mesh_hash`]), the
//! facet count, the method and the settings as text, and its rows. [`merge`] refuses shards of
//! another mesh or other settings, overlapping shards and missing rows, naming the shard.

use super::sparse::{sum_by_column, Csr, ViewFactors};
use super::Facets;
use crate::error::{Error, Result};
use crate::formfactor::{self, FormFactorStats};
use crate::progress::Progress;
use crate::scene::FormFactorSettings;
use std::ops::Range;

/// The format tag written into every shard.
pub const SHARD_FORMAT: &str = "radiosity view-factor shard 1";

/// What identifies the matrix a shard belongs to, and which rows it holds.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ShardMeta {
    /// [`SHARD_FORMAT`].
    pub format: String,
    /// [`mesh_hash`] of the facets, 16 hexadecimal digits.
    pub mesh_hash: String,
    /// Number of facets (rows and columns of the whole matrix).
    pub facets: usize,
    /// The form-factor method's name.
    pub method: String,
    /// Every setting that changes a factor, as text (equal text: equal settings).
    pub settings: String,
    /// The rows held, [start, end).
    pub rows: [usize; 2],
    /// Whether rows hold only the part on and right of the diagonal (the pair methods).
    pub upper: bool,
    /// Group names of the whole mesh.
    pub groups: Vec<String>,
    /// Name of each row.
    pub names: Vec<String>,
    /// Group of each row (index into `groups`).
    pub group: Vec<u32>,
    /// Element pairs evaluated and rays cast for these rows, and the seconds taken.
    pub pairs: u64,
    pub rays: u64,
    pub seconds: f64,
}

/// Rows of a facet view-factor matrix (the couplings, sparse) with their metadata.
#[derive(Debug, Clone, PartialEq)]
pub struct Shard {
    pub meta: ShardMeta,
    /// Area of each row.
    pub area: Vec<f64>,
    /// Row r (of the shard) is `indptr[r]..indptr[r + 1]` of `indices` (facet columns,
    /// increasing) and `data` (G).
    pub indptr: Vec<u64>,
    pub indices: Vec<u32>,
    pub data: Vec<f32>,
}

impl Shard {
    /// The shard's rows.
    pub fn rows(&self) -> Range<usize> {
        self.meta.rows[0]..self.meta.rows[1]
    }

    /// Row r of the shard, (column, G).
    fn row(&self, r: usize) -> impl Iterator<Item = (u32, f32)> + '_ {
        let k = self.indptr[r] as usize..self.indptr[r + 1] as usize;
        self.indices[k.clone()]
            .iter()
            .copied()
            .zip(self.data[k].iter().copied())
    }
}

/// A stable hash of the facet geometry: FNV-1a (64 bits) over the facet count and, facet by
/// facet, the pieces, their vertex counts and the bits of every coordinate.
pub fn mesh_hash(facets: &Facets) -> String {
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h ^= b as u64;
            h = h.wrapping_mul(PRIME);
        }
    };
    eat(facets.len() as u64);
    if facets.obstructions > 0 {
        eat(u64::MAX - facets.obstructions as u64);
    }
    for pieces in &facets.pieces {
        eat(pieces.len() as u64);
        for p in pieces {
            eat(p.len() as u64);
            for v in p {
                eat(v.x.to_bits());
                eat(v.y.to_bits());
                eat(v.z.to_bits());
            }
        }
    }
    for &b in &facets.back {
        eat(u64::from(b));
    }
    format!("{h:016x}")
}

/// The settings as the shards compare them.
fn settings_text(settings: &FormFactorSettings, element_size: Option<f64>) -> String {
    format!("{settings:?}; element_size {element_size:?}")
}

/// Rows `rows` of the facet matrix as a shard; facets are cut into elements of at most
/// `element_size` first if given. Obstruction-only facets block views and have no row or
/// column. Memory: the facets, their elements and the rows' non-zeros (at most
/// `memory_budget_mib` of them).
pub fn compute_shard(
    facets: &Facets,
    settings: &FormFactorSettings,
    element_size: Option<f64>,
    rows: Range<usize>,
    memory_budget_mib: u64,
    progress: &dyn Progress,
) -> Result<Shard> {
    let n = facets.rows();
    if rows.start > rows.end || rows.end > n {
        return Err(Error::Invalid {
            message: format!("rows {}:{} are not within the {n} facets", rows.start, rows.end),
            hint: format!("give START:END with 0 <= START <= END <= {n}"),
        });
    }
    let (surfaces, el, element_facet) = super::elements(facets, element_size)?;
    // elements are made facet by facet: a facet range is an element range
    let e0 = element_facet.partition_point(|&f| f < rows.start);
    let e1 = element_facet.partition_point(|&f| f < rows.end);
    let cr = formfactor::compute_rows(&el, &surfaces, settings, e0..e1, memory_budget_mib, progress)?;
    let one_to_one = el.len() == facets.len() && element_facet.iter().enumerate().all(|(i, &f)| i == f);

    // Step: element rows → facet rows (as they are when one to one)
    let mut area = vec![0f64; rows.len()];
    for i in e0..e1 {
        area[element_facet[i] - rows.start] += cr.area[i];
    }
    let mut out = Shard {
        meta: ShardMeta {
            format: SHARD_FORMAT.into(),
            mesh_hash: mesh_hash(facets),
            facets: n,
            method: settings.method.as_str().into(),
            settings: settings_text(settings, element_size),
            rows: [rows.start, rows.end],
            upper: cr.upper,
            groups: facets.groups.clone(),
            names: facets.names[rows.clone()].to_vec(),
            group: facets.group[rows.clone()].to_vec(),
            pairs: cr.stats.pairs,
            rays: cr.stats.rays,
            seconds: cr.stats.seconds,
        },
        area,
        indptr: vec![0],
        indices: Vec::new(),
        data: Vec::new(),
    };
    if one_to_one && n == facets.len() {
        out.indptr = cr.indptr;
        out.indices = cr.indices;
        out.data = cr.data;
        return Ok(out);
    }
    let mut first = e0;
    for f in rows.clone() {
        let last = first + element_facet[first..e1].partition_point(|&g| g == f);
        let entries: Vec<(u32, f64)> = (first..last)
            .flat_map(|i| {
                let k = cr.indptr[i - e0] as usize..cr.indptr[i - e0 + 1] as usize;
                cr.indices[k.clone()]
                    .iter()
                    .zip(&cr.data[k])
                    .map(|(&j, &g)| (element_facet[j as usize] as u32, g as f64))
            })
            .filter(|&(j, _)| (j as usize) < n)
            .collect();
        // upper rows hold each pair of one facet's elements once: the diagonal counts it twice
        let diagonal = cr.upper.then_some((f as u32, 2.0));
        for (j, g) in sum_by_column(entries, diagonal) {
            out.indices.push(j);
            out.data.push(g);
        }
        out.indptr.push(out.indices.len() as u64);
        first = last;
    }
    Ok(out)
}

/// The merged matrix with the facets' groups.
#[derive(Debug, Clone)]
pub struct Merged {
    pub vf: ViewFactors,
    /// Group of each facet, and the group names.
    pub group: Vec<u32>,
    pub groups: Vec<String>,
    pub stats: FormFactorStats,
}

/// Checks that `shards` (each with a label naming it in messages, e.g. its file) are of one
/// mesh and one set of settings and cover every row exactly once; returns their order by row.
pub fn check(shards: &[(String, Shard)]) -> Result<Vec<usize>> {
    let Some((first_label, first)) = shards.first() else {
        return Err(Error::Invalid {
            message: "no shard to merge".into(),
            hint: "give the shard files written by `radiosity viewfactors --rows`".into(),
        });
    };
    let a = &first.meta;
    let same = "merge only the shards of one input computed with the same options";
    for (label, s) in shards {
        let b = &s.meta;
        let refuse = |what: String| {
            Err(Error::Invalid {
                message: format!("{label}: {what}, unlike {first_label}"),
                hint: format!("{same}; recompute this shard with the input and options of the others"),
            })
        };
        if (b.mesh_hash.as_str(), b.facets) != (a.mesh_hash.as_str(), a.facets) {
            return refuse(format!(
                "the shard is of another mesh (hash {}, {} facets; the first has hash {}, {} facets)",
                b.mesh_hash, b.facets, a.mesh_hash, a.facets
            ));
        }
        if b.method != a.method {
            return refuse(format!(
                "the shard was computed with method {}, not {}",
                b.method, a.method
            ));
        }
        if b.settings != a.settings || b.upper != a.upper || b.groups != a.groups {
            return refuse(format!(
                "the shard's settings differ ({} against {})",
                b.settings, a.settings
            ));
        }
    }
    let mut order: Vec<usize> = (0..shards.len()).collect();
    order.sort_by_key(|&k| (shards[k].1.meta.rows[0], shards[k].1.meta.rows[1]));
    let n = a.facets;
    let (mut end, mut previous): (usize, Option<usize>) = (0, None);
    let after = |p: Option<usize>| match p {
        Some(p) => format!("after {}", shards[p].0),
        None => "before the first shard".into(),
    };
    for &k in &order {
        let (label, s) = &shards[k];
        let [s0, s1] = s.meta.rows;
        if s0 < end {
            let p = previous.map(|p| shards[p].0.as_str()).unwrap_or("");
            return Err(Error::Invalid {
                message: format!("{label}: rows {s0}:{s1} overlap the rows of {p} (up to {end})"),
                hint: "give each row range once; leave out the duplicate shard".into(),
            });
        }
        if s0 > end {
            return Err(Error::Invalid {
                message: format!(
                    "rows {end}:{s0} are in no shard (a gap {} and before {label})",
                    after(previous)
                ),
                hint: format!("compute them with `radiosity viewfactors … --rows {end}:{s0}` and add that shard"),
            });
        }
        end = s1;
        previous = Some(k);
    }
    if end < n {
        return Err(Error::Invalid {
            message: format!("rows {end}:{n} are in no shard (a gap {})", after(previous)),
            hint: format!("compute them with `radiosity viewfactors … --rows {end}:{n}` and add that shard"),
        });
    }
    Ok(order)
}

/// The whole matrix from shards that [`check`] accepts: rows in order, the upper parts of the
/// pair methods mirrored. Memory: the non-zeros of the whole matrix, never n².
pub fn merge(shards: Vec<(String, Shard)>) -> Result<Merged> {
    let order = check(&shards)?;
    let mut slots: Vec<Option<Shard>> = shards.into_iter().map(|(_, s)| Some(s)).collect();
    let ordered: Vec<Shard> = order
        .iter()
        .map(|&k| slots[k].take().expect("each shard once"))
        .collect();
    let meta = &ordered[0].meta;
    let n = meta.facets;
    let upper = meta.upper;
    let (mut names, mut group, mut area) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
    let mut stats = FormFactorStats::default();
    for s in &ordered {
        names.extend(s.meta.names.iter().cloned());
        group.extend(s.meta.group.iter().copied());
        area.extend(s.area.iter().copied());
        stats.pairs += s.meta.pairs;
        stats.rays += s.meta.rays;
        stats.seconds += s.meta.seconds;
    }
    let rows = ordered.iter().flat_map(|s| (0..s.rows().len()).map(move |r| (s, r)));
    let coupling = if upper {
        mirrored(n, rows)
    } else {
        Csr::from_rows(n, rows.map(|(s, r)| s.row(r).collect()))
    };
    let groups = meta.groups.clone();
    Ok(Merged {
        vf: ViewFactors { names, area, coupling },
        group,
        groups,
        stats,
    })
}

/// The whole symmetric matrix from rows holding their part on and right of the diagonal.
fn mirrored<'a>(n: usize, rows: impl Iterator<Item = (&'a Shard, usize)> + Clone) -> Csr {
    // Step: count each row's entries: its own, and one per entry above it in its column
    let mut count = vec![0u64; n + 1];
    for (a, (s, r)) in rows.clone().enumerate() {
        for (b, _) in s.row(r) {
            count[a + 1] += 1;
            if b as usize != a {
                count[b as usize + 1] += 1;
            }
        }
    }
    for k in 0..n {
        count[k + 1] += count[k];
    }
    // Step: fill row by row: the mirrored entries (from earlier rows, so in column order)
    // come before the row's own, which start at the diagonal
    let nnz = count[n] as usize;
    let mut next = count.clone();
    let (mut indices, mut data) = (vec![0u32; nnz], vec![0f32; nnz]);
    for (a, (s, r)) in rows.enumerate() {
        for (b, g) in s.row(r) {
            let b = b as usize;
            if b != a {
                let k = next[b] as usize;
                indices[k] = a as u32;
                data[k] = g;
                next[b] += 1;
            }
        }
        // own entries go at the end of row a: after every mirrored one (all from rows < a)
        let own = s.row(r).count() as u64;
        for (k, (b, g)) in ((count[a + 1] - own) as usize..).zip(s.row(r)) {
            indices[k] = b;
            data[k] = g;
        }
    }
    Csr {
        n,
        indptr: count,
        indices,
        data,
    }
}

impl Shard {
    /// The shard as NPZ bytes: a CSR block that `scipy.sparse.load_npz` reads (the rows'
    /// couplings G, shape rows × facets), `area.npy` and the metadata as `meta.json`.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let block = crate::io::matrix::CsrBlock {
            shape: [self.rows().len(), self.meta.facets],
            indptr: self.indptr.clone(),
            indices: self.indices.clone(),
            data: self.data.clone(),
            area: self.area.clone(),
            meta: serde_json::to_string(&self.meta).map_err(|e| Error::Invalid {
                message: format!("the shard's metadata cannot be written: {e}"),
                hint: "report this as a bug".into(),
            })?,
        };
        crate::io::matrix::csr_npz_bytes(&block).map_err(|e| Error::Invalid {
            message: format!("the shard cannot be written: {e}"),
            hint: "report this as a bug".into(),
        })
    }

    /// A shard from [`Shard::to_bytes`]'s bytes, checked whole (`what` names it in errors).
    pub fn from_bytes(bytes: &[u8], what: &str) -> Result<Shard> {
        let block = crate::io::matrix::read_csr_npz(bytes, what)?;
        let bad = |message: String| Error::Invalid {
            message: format!("{what}: {message}"),
            hint: "give a shard written by `radiosity viewfactors --rows` (or radiosity.distributed), unchanged".into(),
        };
        let meta: ShardMeta =
            serde_json::from_str(&block.meta).map_err(|e| bad(format!("meta.json is not a shard's metadata: {e}")))?;
        if meta.format != SHARD_FORMAT {
            return Err(bad(format!(
                "the format is \"{}\", not \"{SHARD_FORMAT}\" (another version wrote it?)",
                meta.format
            )));
        }
        let [s0, s1] = meta.rows;
        let rows = s1.checked_sub(s0).filter(|_| s1 <= meta.facets);
        if rows != Some(block.shape[0]) || block.shape[1] != meta.facets {
            return Err(bad(format!(
                "rows {s0}:{s1} of {} facets do not match its {} × {} block",
                meta.facets, block.shape[0], block.shape[1]
            )));
        }
        if meta.names.len() != block.shape[0]
            || meta.group.len() != block.shape[0]
            || meta.group.iter().any(|&g| g as usize >= meta.groups.len())
        {
            return Err(bad("its names or groups do not match its rows".into()));
        }
        let shard = Shard {
            area: block.area,
            indptr: block.indptr,
            indices: block.indices,
            data: block.data,
            meta,
        };
        let below_diagonal = shard.meta.upper
            && (0..shard.rows().len()).any(|r| shard.row(r).next().is_some_and(|(j, _)| (j as usize) < s0 + r));
        if below_diagonal
            || shard.data.iter().any(|g| !g.is_finite())
            || shard.area.iter().any(|a| !a.is_finite() || *a < 0.0)
        {
            return Err(bad("its values are not those of a view-factor shard".into()));
        }
        Ok(shard)
    }

    /// Writes the shard to `path` (atomically).
    pub fn write(&self, path: &std::path::Path) -> Result<()> {
        let bytes = self.to_bytes()?;
        crate::io::write_atomic(path, |w| w.write_all(&bytes))
    }

    /// Reads a shard file.
    pub fn read(path: &std::path::Path) -> Result<Shard> {
        let bytes = std::fs::read(path).map_err(|e| Error::Io {
            path: path.to_path_buf(),
            message: format!("cannot read the shard: {e}"),
            source: Some(e),
        })?;
        Shard::from_bytes(&bytes, &path.display().to_string())
    }
}

/// About `n / rows_per_task` row ranges covering `0..n`, of about equal work for `method`: the
/// pair methods' shards hold the rows' parts right of the diagonal (row a costs n − 1 − a
/// pairs), so their first ranges are shorter; the receiver-row methods' rows cost the same.
pub fn balanced_rows(n: usize, rows_per_task: usize, method: crate::scene::FormFactorMethod) -> Vec<Range<usize>> {
    use crate::scene::FormFactorMethod::{Hemicube, Hemisphere};
    let tasks = n.div_ceil(rows_per_task.max(1)).max(1);
    let upper = !matches!(method, Hemicube | Hemisphere);
    let work = |a: usize| if upper { (n - a) as f64 } else { 1.0 };
    let total: f64 = (0..n).map(work).sum();
    let mut out = Vec::with_capacity(tasks);
    let (mut start, mut done) = (0, 0.0);
    for a in 0..n {
        done += work(a);
        if done >= total * (out.len() + 1) as f64 / tasks as f64 && out.len() + 1 < tasks {
            out.push(start..a + 1);
            start = a + 1;
        }
    }
    out.push(start..n);
    out
}
