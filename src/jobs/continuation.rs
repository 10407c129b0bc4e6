//! `gearscan continue`: periodic-orbit branches from a seed (the attractor
//! at one parameter value, or a given orbit) or from every stable periodic
//! case of a result directory, continued in a parameter
//! ([`crate::analysis::continuation`]) and written as the `branches` and
//! `bifurcations` tables.

use std::path::{Path, PathBuf};

use crate::analysis::continuation::{Continued, Options, Seed, continue_branches};
use crate::engine::batch::{self, Chain};
use crate::engine::record::{CaseRecord, Class, Status};
use crate::error::{Error, Result, exact};
use crate::io::parquet::{prepare_output_dir, read_table};
use crate::io::schema::{bifurcations, branches, cases, strobe};
use crate::io::table::{Column, Metadata, Values};
use crate::jobs::{metadata, model};
use crate::models::{Model, Named};
use crate::plan::scenario::Scenario;

/// The seed at `value` of `o.param`: integrate the scenario's case there to
/// its attractor, then take its last n strobe samples as the orbit (n the
/// attractor's period, or `period`; at most `o.max_period`).
pub fn seed_at<M: Model>(
    s: &Scenario<M>,
    value: f64,
    period: Option<u32>,
    o: &Options,
) -> Result<Seed<M::Params>> {
    let (param, threads) = (o.param.as_str(), o.threads);
    let mut p = s.params.clone();
    p.set(param, value)?;
    p.validate()?;
    let chains = [Chain::single(0, p.clone(), s.start)];
    let r = batch::collect::<crate::lanes::Wide, M>(&model(s), &s.settings, &chains, threads)
        .pop()
        .expect("one chain gives one record");
    let refuse = |why: String| Error::InvalidValue {
        name: "--seed".into(),
        value: exact(value),
        why,
    };
    if r.status != Status::Ok {
        return Err(refuse(format!("the case {}", r.status)));
    }
    let n = match period {
        Some(0) => return Err(refuse("--period must be at least 1".into())),
        Some(n) => n as usize,
        None if r.class == Class::Periodic => r.period as usize,
        None => {
            return Err(refuse(format!(
                "the attractor there is {}, not periodic; seed elsewhere or pass --period N",
                r.class
            )));
        }
    };
    if n > o.max_period as usize {
        return Err(refuse(format!(
            "the orbit's period {n} is longer than --max-period {}; raise it to follow this orbit",
            o.max_period
        )));
    }
    if n > r.strobe.len() {
        return Err(refuse(format!(
            "--period {n} is longer than the {} recorded periods",
            r.strobe.len()
        )));
    }
    Ok(Seed {
        params: p,
        orbit: r.strobe[r.strobe.len() - n..].to_vec(),
    })
}

/// Continue from `seeds` with the scenario's model.
pub fn run<M: Model>(
    s: &Scenario<M>,
    seeds: &[Seed<M::Params>],
    o: &Options,
) -> Result<Continued<M::Params>> {
    s.params.get(&o.param)?;
    continue_distinct(&model(s), seeds.to_vec(), o)
}

/// Write `c` as `DIR/branches/part-00000.parquet` and
/// `DIR/bifurcations/part-00000.parquet`, the continuation parameter
/// `param` named in their footers; `dir` must be new or empty.
pub fn write<M: Model>(
    dir: &Path,
    s: &Scenario<M>,
    param: &str,
    c: &Continued<M::Params>,
) -> Result<Vec<PathBuf>> {
    let _lock = prepare_output_dir(dir)?;
    write_parts(dir, "part-00000", &metadata(s), param, c)
}

/// Write `c` as part `part` of the `branches` and `bifurcations` tables.
pub fn write_parts<P: Named>(
    dir: &Path,
    part: &str,
    meta: &Metadata,
    param: &str,
    c: &Continued<P>,
) -> Result<Vec<PathBuf>> {
    Ok(vec![
        branches::write_branches(dir, part, &c.points, meta, param)?,
        bifurcations::write_bifurcations(dir, part, &c.bifurcations, meta, param)?,
    ])
}

/// The seed of a stable periodic case of period `period` with strobe
/// samples `strobe`, if its continuation parameter lies in `o`'s range and
/// its period is at most `o.max_period`: its last `period` samples.
fn seed<P: Named>(
    params: &P,
    period: usize,
    strobe: &[(f64, f64)],
    o: &Options,
) -> Option<Seed<P>> {
    let v = params.get(&o.param).ok()?;
    let fits = (1..=o.max_period as usize).contains(&period) && strobe.len() >= period;
    (fits && (o.lo..=o.hi).contains(&v)).then(|| Seed {
        params: params.clone(),
        orbit: strobe[strobe.len() - period..].to_vec(),
    })
}

/// One seed per stable periodic case of `records` whose continuation
/// parameter lies in `o`'s range.
pub fn seeds_of<P: Named>(records: &[CaseRecord<P>], o: &Options) -> Vec<Seed<P>> {
    records
        .iter()
        .filter(|r| r.status == Status::Ok && r.class == Class::Periodic)
        .filter_map(|r| seed(&r.params, r.period as usize, &r.strobe, o))
        .collect()
}

/// Every parameter but the continued one, bit for bit: seeds with equal
/// keys can lie on one branch.
fn key<P: Named>(p: &P, param: &str) -> Vec<u64> {
    P::names(p.harmonics())
        .iter()
        .filter(|n| *n != param)
        .map(|n| p.get(n).unwrap_or(f64::NAN).to_bits())
        .collect()
}

/// True if `seed` lies on a branch of `c` of its own parameters: some
/// branch of its period, or of a period dividing it, passes its parameter
/// value with one of the seed's strobe states there (within 1 % of the
/// orbit's scale, linearly interpolated between the branch's points).
fn covered<P: Named>(seed: &Seed<P>, c: &Continued<P>, param: &str) -> bool {
    let k = key(&seed.params, param);
    let v = seed.params.get(param).unwrap_or(f64::NAN);
    let scale = 1.0
        + seed
            .orbit
            .iter()
            .fold(0.0f64, |m, u| m.max(u.0.abs()).max(u.1.abs()));
    let n = seed.orbit.len() as u32;
    c.points.windows(2).any(|w| {
        let (a, b) = (&w[0], &w[1]);
        if a.branch != b.branch || !n.is_multiple_of(a.period) || key(&a.params, param) != k {
            return false;
        }
        let (va, vb) = (
            a.params.get(param).unwrap_or(f64::NAN),
            b.params.get(param).unwrap_or(f64::NAN),
        );
        if !((va <= v && v <= vb) || (vb <= v && v <= va)) {
            return false;
        }
        let th = if vb != va { (v - va) / (vb - va) } else { 0.0 };
        let u = (
            a.u0.0 + th * (b.u0.0 - a.u0.0),
            a.u0.1 + th * (b.u0.1 - a.u0.1),
        );
        seed.orbit
            .iter()
            .any(|s| (s.0 - u.0).hypot(s.1 - u.1) < 1e-2 * scale)
    })
}

/// Continue one branch per distinct orbit among `seeds`: the seeds grouped
/// by every parameter but the continued one ([`continue_groups`]), the
/// groups' branches numbered one after the other.
pub fn continue_distinct<M: Model>(
    model: &M,
    seeds: Vec<Seed<M::Params>>,
    o: &Options,
) -> Result<Continued<M::Params>> {
    let mut keys: Vec<Vec<u64>> = Vec::new();
    let mut groups: Vec<Vec<(usize, Seed<M::Params>)>> = Vec::new();
    for (i, s) in seeds.into_iter().enumerate() {
        let k = key(&s.params, &o.param);
        match keys.iter().position(|x| *x == k) {
            Some(g) => groups[g].push((i, s)),
            None => {
                keys.push(k);
                groups.push(vec![(i, s)]);
            }
        }
    }
    let mut all = Continued::empty();
    for c in continue_groups(model, groups, o)? {
        all.append(c, 0);
    }
    Ok(all)
}

/// Continue one branch per distinct orbit in each group of seeds (each
/// seed with the index its results name it by), every group on its own:
/// in waves, each wave the first pending seed of every group side by side,
/// after which every seed on a branch of its group is dropped; a group
/// stops at `o.max_branches`. A group's result does not depend on the
/// groups beside it, so a scan's lines continued together equal each line
/// continued alone.
pub fn continue_groups<M: Model>(
    model: &M,
    groups: Vec<Vec<(usize, Seed<M::Params>)>>,
    o: &Options,
) -> Result<Vec<Continued<M::Params>>> {
    let mut out: Vec<Continued<M::Params>> = groups.iter().map(|_| Continued::empty()).collect();
    let mut pending: Vec<std::collections::VecDeque<(usize, Seed<M::Params>)>> =
        groups.into_iter().map(Into::into).collect();
    loop {
        let wave: Vec<usize> = (0..pending.len())
            .filter(|&g| !pending[g].is_empty() && out[g].branches.len() < o.max_branches)
            .collect();
        if wave.is_empty() {
            return Ok(out);
        }
        let firsts: Vec<(usize, Seed<M::Params>)> = wave
            .iter()
            .filter_map(|&g| pending[g].pop_front())
            .collect();
        let seeds: Vec<Seed<M::Params>> = firsts.iter().map(|f| f.1.clone()).collect();
        let c = continue_branches(model, &seeds, o)?;
        for (j, &g) in wave.iter().enumerate() {
            out[g].append(c.of_seed(j), firsts[j].0);
            let done = &out[g];
            pending[g].retain(|(_, s)| !covered(s, done, &o.param));
        }
    }
}

/// Strobe samples (k, x, v) by case (chain, index).
type Samples = std::collections::HashMap<(u64, u64), Vec<(u64, f64, f64)>>;

/// Seeds from every stable periodic case of a sweep, scan or grid
/// directory's `cases` and `strobe` tables, for the scenario's model.
pub fn seeds_from<M: Model>(
    s: &Scenario<M>,
    dir: &Path,
    o: &Options,
) -> Result<Vec<Seed<M::Params>>> {
    let bad = |why: String| Error::Parse {
        name: "--from".into(),
        text: dir.display().to_string(),
        why,
    };
    let cases = read_table(dir, cases::TABLE)?;
    let strobe = read_table(dir, strobe::TABLE)?;
    let col = |t: &[Column], name: &str| t.iter().position(|c| c.name == name);
    let get = |t: &'_ [Column], name: &str| -> Result<usize> {
        col(t, name).ok_or_else(|| bad(format!("its table has no `{name}` column")))
    };
    for (label, value) in M::labels(&s.model) {
        let ok = match col(&cases, label).map(|i| &cases[i].values) {
            Some(Values::Str(v)) => v.iter().all(|x| *x == value),
            _ => false,
        };
        if !ok {
            return Err(bad(format!(
                "its cases are not all of {label} = {value}; choose the model to match"
            )));
        }
    }
    let u = |v: &Values, i: usize| match v {
        Values::U32(x) => x[i] as u64,
        Values::U64(x) => x[i],
        _ => u64::MAX,
    };
    let text = |v: &Values, i: usize| match v {
        Values::Str(x) => x[i].clone(),
        _ => String::new(),
    };
    let (ch, ix) = (get(&cases, "chain")?, get(&cases, "index")?);
    let (cl, st, pe) = (
        get(&cases, "class")?,
        get(&cases, "status")?,
        get(&cases, "period")?,
    );
    let mut samples: Samples = Default::default();
    let (sc, si, sk, sx, sv) = (
        get(&strobe, "chain")?,
        get(&strobe, "index")?,
        get(&strobe, "k")?,
        get(&strobe, "x")?,
        get(&strobe, "v")?,
    );
    let f = |v: &Values, i: usize| match v {
        Values::F64(x) => x[i],
        _ => f64::NAN,
    };
    for i in 0..strobe[sc].values.len() {
        samples
            .entry((u(&strobe[sc].values, i), u(&strobe[si].values, i)))
            .or_default()
            .push((
                u(&strobe[sk].values, i),
                f(&strobe[sx].values, i),
                f(&strobe[sv].values, i),
            ));
    }
    // The parameter columns: every float column whose first value the
    // model takes as that parameter, however many harmonics the run had.
    let takes = |c: &Column| match &c.values {
        Values::F64(v) => v
            .first()
            .is_some_and(|&x| s.params.clone().set(&c.name, x).is_ok()),
        _ => false,
    };
    let names: Vec<(&str, usize)> = cases
        .iter()
        .enumerate()
        .filter(|(_, c)| takes(c))
        .map(|(i, c)| (c.name.as_str(), i))
        .collect();
    let mut records = Vec::new();
    for i in 0..cases[ch].values.len() {
        let class = text(&cases[cl].values, i);
        let status = text(&cases[st].values, i);
        if class != "periodic" || status != "ok" {
            continue;
        }
        let Some(mut ss) = samples.remove(&(u(&cases[ch].values, i), u(&cases[ix].values, i)))
        else {
            continue;
        };
        let mut p = s.params.clone();
        for (n, c) in &names {
            p.set(n, f(&cases[*c].values, i))?;
        }
        ss.sort_by_key(|s| s.0);
        let strobe: Vec<(f64, f64)> = ss.iter().map(|s| (s.1, s.2)).collect();
        let period = u(&cases[pe].values, i) as usize;
        records.extend(seed(&p, period, &strobe, o));
    }
    if records.is_empty() {
        return Err(bad(format!(
            "no stable periodic case with {} in {}:{}",
            o.param, o.lo, o.hi
        )));
    }
    Ok(records)
}

/// One chunk of a scan's wave for [`of_sweep`]: its records, its jumps
/// (to be explained) and the first branch id it numbers from.
pub type ChunkOrbits<'a, P> = (
    &'a [CaseRecord<P>],
    &'a mut [crate::analysis::sweep::JumpRow],
    u32,
);

/// A scan's `[continuation]` for a wave of chunks, each given as its
/// records, its jumps and the first branch id it numbers from (so that ids
/// are unique across a directory's chunks): the branches of every line's
/// stable periodic cases over the sweep's ω range, every line of the wave
/// side by side in the lanes, and each jump explained by the bifurcation
/// it falls off. A chunk's result is the same whatever chunks share its
/// wave, so resumed and sharded runs write the same tables.
pub fn of_sweep<M: Model>(
    s: &Scenario<M>,
    chunks: &mut [ChunkOrbits<'_, M::Params>],
    threads: usize,
) -> Result<Option<Vec<Continued<M::Params>>>> {
    let (Some(section), Some(sw)) = (&s.continuation, &s.sweep) else {
        return Ok(None);
    };
    let ws = sw.omega.values();
    let o = Options {
        param: "omega".into(),
        lo: ws.iter().copied().fold(f64::INFINITY, f64::min),
        hi: ws.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        ds_max: section.ds_max,
        ds: section.ds_max.min(Options::default().ds),
        max_period: section.max_period,
        threads,
        ..Options::default()
    };
    // One group per line (its parameters but ω), numbered by chunk.
    let mut groups: Vec<Vec<(usize, Seed<M::Params>)>> = Vec::new();
    let mut owner: Vec<usize> = Vec::new();
    for (c, (records, _, _)) in chunks.iter().enumerate() {
        let mut keys: Vec<Vec<u64>> = Vec::new();
        for (i, seed) in seeds_of(records, &o).into_iter().enumerate() {
            let k = key(&seed.params, &o.param);
            let g = match keys.iter().position(|x| *x == k) {
                Some(g) => groups.len() - keys.len() + g,
                None => {
                    keys.push(k);
                    groups.push(Vec::new());
                    owner.push(c);
                    groups.len() - 1
                }
            };
            groups[g].push((i, seed));
        }
    }
    let mut out: Vec<Continued<M::Params>> = chunks.iter().map(|_| Continued::empty()).collect();
    for (g, c) in continue_groups(&model(s), groups, &o)?
        .into_iter()
        .enumerate()
    {
        out[owner[g]].append(c, 0);
    }
    let line = sw.line.as_ref().map(|a| a.name.as_str());
    for ((_, jumps, base), c) in chunks.iter_mut().zip(&mut out) {
        c.renumber(*base);
        crate::analysis::continuation::explain(jumps, c, line);
    }
    Ok(Some(out))
}
