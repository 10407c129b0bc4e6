//! Plans: the chains of cases a scenario asks for.
//!
//! A grid is one chain per case (every case from the same initial state),
//! numbered in row-major order over the axes (the first axis varies slowest),
//! so a case id is a pure function of the scenario.

use crate::model::Params;
use crate::run::Chain;
use crate::scenario::Scenario;

/// The cases of a grid scenario, in case-id order.
pub fn grid_cases(s: &Scenario) -> Vec<Params> {
    let mut cases = vec![s.params.clone()];
    for axis in &s.axes {
        let values = axis.range.values();
        cases = cases
            .iter()
            .flat_map(|p| {
                values.iter().map(move |&v| {
                    let mut q = p.clone();
                    q.set(&axis.name, v).expect("axes are validated");
                    q
                })
            })
            .collect();
    }
    cases
}

/// One single-case chain per grid point.
pub fn grid_chains(s: &Scenario) -> Vec<Chain<Params>> {
    grid_cases(s)
        .into_iter()
        .enumerate()
        .map(|(i, p)| Chain {
            id: i as u64,
            points: vec![p],
            start: s.start,
        })
        .collect()
}

/// The lines of a sweep scenario: one per value of the line parameter (one
/// line if there is none), each with its cases at ascending ω.
pub fn sweep_lines(s: &Scenario) -> Vec<crate::sweep::Line<Params>> {
    let Some(sw) = &s.sweep else {
        return Vec::new();
    };
    let omegas = sw.omega.values();
    let values = sw.line.as_ref().map_or(vec![f64::NAN], |a| a.range.values());
    values
        .iter()
        .enumerate()
        .map(|(i, &v)| {
            let mut base = s.params.clone();
            if let Some(a) = &sw.line {
                base.set(&a.name, v).expect("axes are validated");
            }
            crate::sweep::Line {
                id: i as u64,
                value: v,
                points: omegas
                    .iter()
                    .map(|&w| Params {
                        omega: w,
                        ..base.clone()
                    })
                    .collect(),
                start: s.start,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Axis, Range};

    #[test]
    fn grid_is_row_major() {
        let mut s = Scenario::from_preset("paper").unwrap();
        s.axes = vec![
            Axis { name: "f_p".into(), range: Range { start: 1.0, stop: 2.0, count: 2 } },
            Axis { name: "omega".into(), range: Range { start: 0.1, stop: 0.3, count: 3 } },
        ];
        let c = grid_chains(&s);
        assert_eq!(c.len(), 6);
        assert_eq!((c[0].points[0].f_p, c[0].points[0].omega), (1.0, 0.1));
        assert_eq!((c[2].points[0].f_p, c[2].points[0].omega), (1.0, 0.3));
        assert_eq!((c[3].points[0].f_p, c[3].points[0].omega), (2.0, 0.1));
        assert_eq!(c[5].id, 5);
    }
}
