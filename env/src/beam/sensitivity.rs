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
use super::newton::Which;
use super::shape::Shape;
use super::solver::ShapeSolver;
use super::system::System;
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
        let b = load_change(shape, system, p);
        out.nodal.clear();
        out.nodal.extend(b.iter().enumerate().map(|(i, v)| if system.is_fixed(i) { 0.0 } else { *v }));
        system.solve_again(&mut out.nodal);
        self.contact_motion(shape, p, &b, out);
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

    /// Adds to `out.nodal` (the response with the contacts held) the response to the
    /// contacts' own motion: the rate of each position unknown from Newton's Jacobian, times
    /// the shape's response to moving it. `b` is the load change of [`load_change`].
    fn contact_motion(&self, shape: &Shape, p: &Perturbation, b: &[f64], out: &mut Sensitivity) {
        let (system, newton) = (self.system(), self.newton());
        if newton.unknowns.is_empty() {
            return;
        }
        let mut jac = newton.clone();
        let mut rate = Vec::new();
        if position_rates(&mut jac, system, shape, p, b, &out.nodal, &mut rate) {
            add_contact_responses(newton, system, &rate, &mut out.nodal);
        }
    }
}

/// The rates of the contact-position unknowns of the last solve (`newton`'s, with the
/// system's factorisation) for the load change `b` of [`load_change`] and the response
/// `held` with the contacts held, into `rate` (in unknown order): `J rate = −∂r/∂p`. False
/// when the Jacobian is singular. `newton`'s projection cache is filled on the way.
pub(super) fn position_rates(
    newton: &mut super::newton::Newton,
    system: &System,
    shape: &Shape,
    p: &Perturbation,
    b: &[f64],
    held: &[f64],
    rate: &mut Vec<f64>,
) -> bool {
    let m = newton.unknowns.len();
    let mut a = newton.jacobian(system).to_vec();
    rate.clear();
    rate.extend((0..m).map(|i| {
        let u = newton.unknowns[i];
        let theta = 2 * u.node + 1;
        let mut rate = -newton.residual_change(i, system, held, b[theta]);
        // A peel couple √(2γEI) moves with the lifted side's stiffness.
        if u.target != 0.0 {
            let lifted = if u.which == Which::Start { u.node - 1 } else { u.node };
            let d = &shape.elements[lifted];
            rate += u.target * at(&p.stiffness, d.cell) / (2.0 * d.ei);
        }
        rate
    }));
    crate::math::dense::solve_in_place(&mut a, rate, m)
}

/// Adds to `nodal` the shape's response to the contact-position rates `rate` (in unknown
/// order).
pub(super) fn add_contact_responses(newton: &super::newton::Newton, system: &System, rate: &[f64], nodal: &mut [f64]) {
    let mut response = Vec::new();
    for (k, &r) in rate.iter().enumerate() {
        newton.move_response(k, system, &mut response);
        for (v, d) in nodal.iter_mut().zip(&response) {
            *v += r * d;
        }
        let u = newton.unknowns[k];
        if u.which != Which::Point {
            nodal[2 * u.node + 1] += -u.bend * r;
        }
    }
}

/// `b = ∂f/∂p − ∂K/∂p u` of `shape`, element by element (resting elements hand their weight
/// to the ground, as in the assembly).
fn load_change(shape: &Shape, system: &System, p: &Perturbation) -> Vec<f64> {
    let mut b = Vec::new();
    load_change_into(shape, system, p, &mut b);
    b
}

/// [`load_change`] into a reused buffer.
pub(super) fn load_change_into(shape: &Shape, system: &System, p: &Perturbation, b: &mut Vec<f64>) {
    let nn = shape.nodes.len();
    b.clear();
    b.resize(2 * nn, 0.0);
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
