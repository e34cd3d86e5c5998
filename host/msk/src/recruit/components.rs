//! The independent parts of a recruitment problem: connected components of the bipartite graph
//! of actuators and equilibrium rows (an actuator joins the rows of the coordinates it acts on).

use super::problem::Layout;

/// Connected components of the actuator–row graph: per component, its rows and actuators
/// (ascending), and the actuators on no row each alone.
pub(super) fn components(layout: &Layout) -> Vec<(Vec<usize>, Vec<usize>)> {
    let n = layout.n_rows;
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for a in &layout.actuators {
        if let Some((&first, rest)) = a.coords.split_first() {
            for &r in rest {
                let (x, y) = (find(&mut parent, first), find(&mut parent, r));
                if x != y {
                    parent[x.max(y)] = x.min(y);
                }
            }
        }
    }
    let mut comp_of_root = vec![usize::MAX; n];
    let mut comps: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
    for r in 0..n {
        let root = find(&mut parent, r);
        if comp_of_root[root] == usize::MAX {
            comp_of_root[root] = comps.len();
            comps.push((Vec::new(), Vec::new()));
        }
        comps[comp_of_root[root]].0.push(r);
    }
    for (i, a) in layout.actuators.iter().enumerate() {
        match a.coords.first() {
            Some(&r) => {
                let c = comp_of_root[find(&mut parent, r)];
                comps[c].1.push(i);
            }
            None => comps.push((Vec::new(), vec![i])),
        }
    }
    comps
}
