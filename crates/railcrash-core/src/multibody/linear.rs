//! The train linearised about a state of a run: its tangent stiffness and damping from the
//! model's own force elements (central differences of the forces, each on a copy of the
//! state, so that no history moves), and the modes that grow.
//!
//! Each free body has six degrees of freedom: its translation and a small rotation, both
//! in the world frame. K = −∂F/∂q and C = −∂F/∂q̇ are the forces' and torques' tangents.
//! A mode of M⁻¹K_s (K_s the symmetric part) with ω² < 0 grows as e^(λt): undamped
//! λ₀ = √(−ω²); with its modal damping c = φᵀM^(−½)CM^(−½)φ, λ = −c/2 + √(c²/4 − ω²).

use nalgebra::{DMatrix, DVector, SymmetricEigen, UnitQuaternion};

use super::elements::{Motion, V3};
use super::model::Model;
use super::run::forces_at;
use super::state::State;

/// The tangent of the forces about a state.
#[derive(Debug)]
pub struct Tangent {
    /// (body, component): 0–2 translation x, y, z; 3–5 rotation about x, y, z.
    pub dofs: Vec<(usize, usize)>,
    /// Mass or principal inertia (about the world axes, from the body's) per dof, kg or kg·m².
    pub mass: DVector<f64>,
    pub k: DMatrix<f64>,
    pub c: DMatrix<f64>,
}

/// A mode that grows: its rates (1/s) and its shape (mass-normalised, per dof).
#[derive(Debug)]
pub struct Mode {
    pub growth_rate: f64,
    pub undamped_rate: f64,
    pub shape: DVector<f64>,
}

fn load(s: &State, dofs: &[(usize, usize)]) -> DVector<f64> {
    DVector::from_iterator(
        dofs.len(),
        dofs.iter()
            .map(|&(b, c)| if c < 3 { s.f[b][c] } else { s.t[b][c - 3] }),
    )
}

fn moved(s: &State, b: usize, c: usize, h: f64, velocity: bool) -> State {
    let mut p = s.clone();
    let mut e = V3::zeros();
    e[c % 3] = h;
    match (c < 3, velocity) {
        (true, false) => p.x[b] += e,
        (true, true) => p.v[b] += e,
        (false, false) => {
            p.q[b] = UnitQuaternion::from_scaled_axis(e) * p.q[b];
            p.r[b] = p.q[b].to_rotation_matrix().into_inner();
            // The same angular velocity in the world, seen from the turned body.
            p.w[b] = p.r[b].transpose() * p.w_world[b];
        }
        (false, true) => {
            p.w_world[b] += e;
            p.w[b] = p.r[b].transpose() * p.w_world[b];
        }
    }
    p
}

/// The tangent stiffness and damping of `m` about `s` (displacement step `h` m or rad).
pub fn tangent(m: &Model, s: &State, h: f64) -> Tangent {
    let dofs: Vec<(usize, usize)> = m
        .bodies
        .iter()
        .enumerate()
        .filter(|(_, b)| b.motion == Motion::Free)
        .flat_map(|(i, _)| (0..6).map(move |c| (i, c)))
        .collect();
    let n = dofs.len();
    let mass = DVector::from_iterator(
        n,
        dofs.iter().map(|&(b, c)| {
            let body = &m.bodies[b];
            if c < 3 {
                body.mass
            } else {
                // The inertia about world axis c of a body turned by r: (R I Rᵀ)_cc.
                let r = &s.r[b];
                (0..3)
                    .map(|j| r[(c - 3, j)] * r[(c - 3, j)] * body.inertia[j])
                    .sum()
            }
        }),
    );
    let mut k = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    for (j, &(b, comp)) in dofs.iter().enumerate() {
        for (velocity, out) in [(false, &mut k), (true, &mut c)] {
            let mut plus = moved(s, b, comp, h, velocity);
            let mut minus = moved(s, b, comp, -h, velocity);
            forces_at(m, &mut plus);
            forces_at(m, &mut minus);
            let df = (load(&plus, &dofs) - load(&minus, &dofs)) / (2.0 * h);
            out.set_column(j, &(-df));
        }
    }
    Tangent { dofs, mass, k, c }
}

/// The modes of `t` that grow (ω² < 0), fastest first.
pub fn growing_modes(t: &Tangent) -> Vec<Mode> {
    let inv_sqrt = t.mass.map(|m| 1.0 / m.sqrt());
    let scale = |a: &DMatrix<f64>| {
        let sym = 0.5 * (a + a.transpose());
        DMatrix::from_fn(sym.nrows(), sym.ncols(), |i, j| {
            sym[(i, j)] * inv_sqrt[i] * inv_sqrt[j]
        })
    };
    let ks = scale(&t.k);
    let cs = scale(&t.c);
    let eig = SymmetricEigen::new(ks);
    let mut modes: Vec<Mode> = eig
        .eigenvalues
        .iter()
        .enumerate()
        .filter(|(_, &w2)| w2 < 0.0)
        .map(|(i, &w2)| {
            let phi = eig.eigenvectors.column(i).into_owned();
            let damping = (phi.transpose() * &cs * &phi)[(0, 0)];
            let rate = -0.5 * damping + (0.25 * damping * damping - w2).sqrt();
            Mode {
                growth_rate: rate,
                undamped_rate: (-w2).sqrt(),
                shape: phi.component_mul(&inv_sqrt),
            }
        })
        .collect();
    modes.sort_by(|a, b| b.growth_rate.total_cmp(&a.growth_rate));
    modes
}

/// What the growing modes do at each coupler.
#[derive(Debug)]
pub struct Margins {
    /// Growth rates of the growing modes, damped and undamped, 1/s (fastest first).
    pub rates: Vec<f64>,
    pub undamped: Vec<f64>,
    /// Per mode and coupler: the lateral and vertical offset between the coupler's two
    /// mounting bases in the mode's shape, relative to the mode's largest such offset.
    pub lateral: Vec<Vec<f64>>,
    pub vertical: Vec<Vec<f64>>,
    /// Per mode: the share of its kinetic energy in the car bodies' sideways motion
    /// (translation y and yaw), -: near 1 for the train's sawtooth, near 0 for a mode of
    /// the mounting bases or the running gear alone.
    pub body_lateral_share: Vec<f64>,
}

/// The growing modes of `m` about `s` (at most `keep`), and where each acts.
pub fn margins(m: &Model, s: &State, keep: usize) -> Margins {
    let t = tangent(m, s, 1e-6);
    let index = |b: usize, c: usize| t.dofs.iter().position(|&d| d == (b, c));
    let modes = growing_modes(&t);
    let mut out = Margins {
        rates: vec![],
        undamped: vec![],
        lateral: vec![],
        vertical: vec![],
        body_lateral_share: vec![],
    };
    let bodies: Vec<usize> = m.cars.iter().map(|c| c.body).collect();
    for mode in modes.iter().take(keep) {
        let offset = |c: usize| -> Vec<f64> {
            m.couplers
                .iter()
                .map(|cp| {
                    let at = |b| index(b, c).map_or(0.0, |i| mode.shape[i]);
                    at(cp.b) - at(cp.a)
                })
                .collect()
        };
        let (lat, ver) = (offset(1), offset(2));
        let top = lat
            .iter()
            .chain(&ver)
            .fold(0.0f64, |a, &x| a.max(x.abs()))
            .max(1e-300);
        let energy = |i: usize| t.mass[i] * mode.shape[i] * mode.shape[i];
        let total: f64 = (0..t.dofs.len()).map(energy).sum();
        let sideways: f64 = t
            .dofs
            .iter()
            .enumerate()
            .filter(|(_, &(b, c))| (c == 1 || c == 5) && bodies.contains(&b))
            .map(|(i, _)| energy(i))
            .sum();
        out.body_lateral_share.push(sideways / total.max(1e-300));
        out.rates.push(mode.growth_rate);
        out.undamped.push(mode.undamped_rate);
        out.lateral.push(lat.iter().map(|x| x / top).collect());
        out.vertical.push(ver.iter().map(|x| x / top).collect());
    }
    out
}
