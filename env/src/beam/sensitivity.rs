//! Sensitivity of the shape to the model data, by implicit differentiation on the active
//! set.
//!
//! With contacts held where they are, the shape is linear in the loads:
//! `∂u/∂p = K_free⁻¹ ∂f/∂p`, one back-substitution with the solve's factorisation. The
//! contacts also move, though: a contact point must stay tangent, and moving it moves its
//! reaction, a couple `R dp` that changes the shape at first order. So the contact positions'
//! own rates `p'` solve `J p' = −∂r/∂p` with the placement Jacobian `J` of the residuals `r`
//! (tangency at points, couples at zone edges, less an adhesive ground's peel couple), and
//! their responses are added. (Without adhesion a zone edge moving changes the shape only at
//! second order, since `w'' = g''` there; the formula includes it anyway.)

use super::element;
use super::shape::Shape;
use super::solver::ShapeSolver;
use crate::error::{Error, Result};
use crate::math::poly::Quartic;

/// The rate of change of the model data with respect to one parameter, per problem cell.
/// Empty vectors mean "no change".
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Perturbation {
    /// ∂κ/∂p per cell (1/m per unit p).
    pub curvature: Vec<f64>,
    /// ∂q/∂p per cell (N/m per unit p).
    pub load: Vec<f64>,
    /// ∂EI/∂p per cell (N·m² per unit p).
    pub stiffness: Vec<f64>,
}

/// ∂(shape)/∂p for one parameter.
#[derive(Clone, Debug, Default)]
pub struct Sensitivity {
    /// ∂(nodal unknowns)/∂p, interleaved `(∂w_i, ∂θ_i)`.
    pub nodal: Vec<f64>,
    polys: Vec<Quartic>,
}

fn at(v: &[f64], i: usize) -> f64 {
    v.get(i).copied().unwrap_or(0.0)
}

impl ShapeSolver {
    /// The sensitivity of `shape` to `p`. `shape` must come from this solver's last solve
    /// (the factorisation is reused).
    pub fn sensitivity(&self, shape: &Shape, p: &Perturbation) -> Result<Sensitivity> {
        let mut out = Sensitivity::default();
        self.sensitivity_into(shape, p, &mut out)?;
        Ok(out)
    }

    /// [`ShapeSolver::sensitivity`] into a reused buffer.
    pub fn sensitivity_into(&self, shape: &Shape, p: &Perturbation, out: &mut Sensitivity) -> Result<()> {
        if shape.solve_id != self.last_solve_id() || !shape.is_solved() {
            return Err(Error::invalid(
                "sensitivity request",
                "the shape is not this solver's latest solution; solve it again first",
            ));
        }
        let system = self.system();
        let nn = shape.nodes.len();
        // b = ∂f/∂p − ∂K/∂p u, element by element (resting elements hand their weight to
        // the ground, as in the assembly).
        let mut b = vec![0.0; 2 * nn];
        for (e, d) in shape.elements.iter().enumerate() {
            let (dk, dei) = (at(&p.curvature, d.cell), at(&p.stiffness, d.cell));
            let dq = if d.resting.is_some() { 0.0 } else { at(&p.load, d.cell) };
            if dk == 0.0 && dq == 0.0 && dei == 0.0 {
                continue;
            }
            let mut df = element::load(d.ei, dk, dq, d.h);
            if dei != 0.0 {
                let fk = element::load(dei, d.kappa, 0.0, d.h);
                let k = element::stiffness(dei, d.h);
                let u = system.element_unknowns(e);
                for a in 0..4 {
                    df[a] += fk[a] - (0..4).map(|c| k[a][c] * u[c]).sum::<f64>();
                }
            }
            for a in 0..4 {
                b[2 * e + a] += df[a];
            }
        }
        out.nodal.clear();
        out.nodal.extend(b.iter().enumerate().map(|(i, v)| if system.is_fixed(i) { 0.0 } else { *v }));
        system.solve_again(&mut out.nodal);
        // The contacts' own motion.
        let newton = self.newton();
        let m = newton.unknowns.len();
        if m > 0 {
            let mut jac = newton.clone();
            let j = jac.jacobian(system).to_vec();
            let mut rate: Vec<f64> = (0..m)
                .map(|i| {
                    let u = newton.unknowns[i];
                    let theta = 2 * u.node + 1;
                    let mut rate = -newton.residual_change(i, system, &out.nodal, b[theta]);
                    // A peel couple √(2γEI) moves with the lifted side's stiffness.
                    if u.target != 0.0 {
                        let lifted = if u.which == super::newton::Which::Start { u.node - 1 } else { u.node };
                        let d = &shape.elements[lifted];
                        rate += u.target * at(&p.stiffness, d.cell) / (2.0 * d.ei);
                    }
                    rate
                })
                .collect();
            let mut a = j.clone();
            if crate::math::dense::solve_in_place(&mut a, &mut rate, m) {
                let mut response = Vec::new();
                for (k, &r) in rate.iter().enumerate() {
                    newton.move_response(k, system, &mut response);
                    for (v, d) in out.nodal.iter_mut().zip(&response) {
                        *v += r * d;
                    }
                    let u = newton.unknowns[k];
                    if u.which != super::newton::Which::Point {
                        out.nodal[2 * u.node + 1] += -u.bend * r;
                    }
                }
            }
        }
        out.polys.clear();
        for (e, d) in shape.elements.iter().enumerate() {
            let u = [out.nodal[2 * e], out.nodal[2 * e + 1], out.nodal[2 * e + 2], out.nodal[2 * e + 3]];
            let r = if d.resting.is_some() {
                0.0
            } else {
                at(&p.load, d.cell) / d.ei - d.q * at(&p.stiffness, d.cell) / (d.ei * d.ei)
            };
            out.polys.push(element::local_shape(&u, d.h, r));
        }
        Ok(())
    }
}

impl Sensitivity {
    /// ∂w(s)/∂p (m per unit p).
    pub fn height(&self, shape: &Shape, s: f64) -> f64 {
        let (e, t) = shape.locate(s);
        self.polys[e].eval(t)
    }

    /// ∂w'(s)/∂p.
    pub fn slope(&self, shape: &Shape, s: f64) -> f64 {
        let (e, t) = shape.locate(s);
        self.polys[e].d1(t) / shape.elements[e].h
    }

    /// ∂(contraction L − X)/∂p = ∫ w' ∂w' ds.
    pub fn contraction(&self, shape: &Shape) -> f64 {
        let mut sum = 0.0;
        for (e, d) in shape.elements.iter().enumerate() {
            let mut acc = 0.0;
            for &(t, wt) in &element::GAUSS4 {
                acc += wt * (shape.polys[e].d1(t) / d.h) * (self.polys[e].d1(t) / d.h);
            }
            sum += acc * d.h;
        }
        sum
    }

    /// ∂(peak height)/∂p: the height sensitivity at the peak (the peak's own motion does not
    /// change its height to first order).
    pub fn peak_height(&self, shape: &Shape) -> f64 {
        self.height(shape, shape.peak().1)
    }
}
