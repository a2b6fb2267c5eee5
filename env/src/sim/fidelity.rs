//! Which physics the crawl runs on: the small-slope beam ([`crate::beam`], fast, exact only
//! for small slopes) or the geometrically exact elastica ([`crate::elastica`]), chosen per
//! solved shape by [`Fidelity`].
//!
//! Every solved shape of the simulator is a [`CrawlShape`]: the small-slope shape (always
//! solved: it is cheap, it decides `auto`, and it starts the elastica), and the exact one
//! when the fidelity asks for it. Everything the crawl reads from a shape — horizontal
//! positions, contact loads for the anchoring, the clearance, the profile a plant shows —
//! comes from the exact shape when there is one, else from the small-slope one.
//!
//! `auto` solves the exact shape when the small-slope shape's maximum slope reaches
//! [`AUTO_SLOPE_THRESHOLD`]. A move between two shapes of different fidelity (a phase
//! crossing the threshold) is anchored on the exact model at both ends (the simulator
//! solves the missing exact counterpart), so the hand-over adds no spurious shift from the
//! two models' different contractions.

use crate::beam::contact::ContactLoad;
use crate::beam::{Shape, ShapeProblem, Side};
use crate::elastica::{solve_elastica_seeded, ElasticaOptions, ElasticaShape};
use crate::error::{Error, Result};
use crate::plant::Profile;

/// The small-slope maximum slope (rad) from which `auto` solves the exact shape. Chosen from
/// the measured error curve (`cargo run --release -p inchworm --example fidelity_curve`, README
/// "Fidelity at large slopes") for a tolerance of 0.1 mm shape RMS: of 1 020 shapes, those
/// below 0.12 rad are off by at most 0.06 mm RMS (0.09 mm max); from 0.13 rad on, 0.15 mm.
pub const AUTO_SLOPE_THRESHOLD: f64 = 0.12;

/// Elements of the crawl's exact (elastica) shapes: the elastica's default. 150 were measured
/// (`cargo run --release -p inchworm --example fidelity_cost -- 30 100`: against 300, points a
/// median 1.7 µm apart, at most 37 µm, displacement per cycle within 12 µm) and would halve
/// the cost, but the paper's gaits then crawl 2.4 µm per cycle apart from the small-slope
/// model and warm and cold solves of the large arch 12 µm apart (README "Fidelity at large
/// slopes").
pub const CRAWL_ELASTICA_SEGMENTS: usize = 300;

/// Which shape model the crawl simulator solves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Fidelity {
    /// The small-slope beam everywhere (the fastest; off by millimetres on steep arches).
    #[default]
    SmallSlope,
    /// The geometrically exact elastica everywhere.
    Exact,
    /// Small-slope below [`AUTO_SLOPE_THRESHOLD`], exact from it on.
    Auto,
}

impl Fidelity {
    /// Every fidelity, in the order of the option's documentation.
    pub const ALL: [Fidelity; 3] = [Fidelity::SmallSlope, Fidelity::Exact, Fidelity::Auto];

    /// The option value: `"small_slope"`, `"exact"` or `"auto"`.
    pub fn name(self) -> &'static str {
        match self {
            Fidelity::SmallSlope => "small_slope",
            Fidelity::Exact => "exact",
            Fidelity::Auto => "auto",
        }
    }

    /// The fidelity an option value names; the error lists the values there are.
    pub fn parse(value: &str) -> Result<Fidelity> {
        Fidelity::ALL
            .into_iter()
            .find(|f| f.name() == value)
            .ok_or_else(|| Error::invalid("fidelity", format!("'{value}' is not small_slope, exact or auto")))
    }

    /// True if a shape whose small-slope maximum slope is `slope` (rad) is solved exactly.
    pub fn solves_exactly(self, slope: f64) -> bool {
        match self {
            Fidelity::SmallSlope => false,
            Fidelity::Exact => true,
            Fidelity::Auto => !(slope < AUTO_SLOPE_THRESHOLD),
        }
    }
}

/// One solved shape of the crawl: the small-slope shape, and the exact one when the
/// fidelity solved it (then it is the one the crawl uses).
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct CrawlShape {
    /// The small-slope shape (always solved).
    pub small: Shape,
    /// The geometrically exact shape at the same voltages, if solved.
    pub exact: Option<ElasticaShape>,
    /// The maximum slope of the shape the crawl uses (rad), found once when solved (see
    /// [`CrawlShape::max_slope`]).
    pub slope: f64,
}

impl Clone for CrawlShape {
    fn clone(&self) -> Self {
        let mut c = CrawlShape::default();
        c.clone_from(self);
        c
    }

    /// Reuses the buffers (the simulator copies shapes every sub-step).
    fn clone_from(&mut self, o: &Self) {
        self.small.clone_from(&o.small);
        self.slope = o.slope;
        match (&mut self.exact, &o.exact) {
            (Some(mine), Some(theirs)) => mine.clone_from(theirs),
            (mine, theirs) => mine.clone_from(theirs),
        }
    }
}

impl CrawlShape {
    /// The fidelity that produced the shape the crawl uses: small-slope or exact.
    pub fn fidelity(&self) -> Fidelity {
        if self.exact.is_some() {
            Fidelity::Exact
        } else {
            Fidelity::SmallSlope
        }
    }

    /// The shape the crawl uses, as a profile (body frame).
    pub fn profile(&self) -> &dyn Profile {
        match &self.exact {
            Some(e) => e,
            None => &self.small,
        }
    }

    /// The geometry the anchoring reads.
    pub(crate) fn geometry(&self) -> &dyn Geometry {
        match &self.exact {
            Some(e) => e,
            None => &self.small,
        }
    }

    /// The maximum slope of the shape the crawl uses (rad): `max |θ|` of the exact shape,
    /// `max |w'|` of the small-slope one.
    pub fn max_slope(&self) -> f64 {
        self.slope
    }

    /// Sets [`CrawlShape::slope`] from the shapes (after a solve).
    pub(crate) fn find_slope(&mut self) {
        self.slope = match &self.exact {
            Some(e) => e.max_angle(),
            None => self.small.max_slope(),
        };
    }

    /// Horizontal span `x(L) − x(0)` of the shape the crawl uses (m).
    pub fn span(&self) -> f64 {
        self.geometry().x_at(self.small.length())
    }
}

/// What the anchoring needs of a shape: where its material points lie horizontally, and
/// the normal loads of its contacts.
pub(crate) trait Geometry {
    /// Horizontal distance of arc length `s` from the back end (m).
    fn x_at(&self, s: f64) -> f64;
    /// The reaction distribution as point loads (replaces `out`'s contents).
    fn loads(&self, out: &mut Vec<ContactLoad>);
}

impl Geometry for Shape {
    fn x_at(&self, s: f64) -> f64 {
        self.x_of(s)
    }

    fn loads(&self, out: &mut Vec<ContactLoad>) {
        self.contact_loads(out);
    }
}

impl Geometry for ElasticaShape {
    fn x_at(&self, s: f64) -> f64 {
        self.x_of(s)
    }

    /// The ground reactions (nodal forces in contact zones, point forces at tangent points),
    /// numbered by the contact interval they lie in.
    fn loads(&self, out: &mut Vec<ContactLoad>) {
        out.clear();
        let mut contact = 0;
        for r in self.reactions.iter().filter(|r| r.ground) {
            while contact + 1 < self.contacts.len() && r.s > self.contacts[contact].1 {
                contact += 1;
            }
            out.push(ContactLoad { s: r.s, normal: r.force, side: Side::Ground, contact });
        }
    }
}

impl Profile for ElasticaShape {
    fn length(&self) -> f64 {
        ElasticaShape::length(self)
    }

    fn point(&self, s: f64) -> (f64, f64) {
        (self.x_of(s), ElasticaShape::height(self, s))
    }

    fn peak(&self) -> (f64, f64) {
        ElasticaShape::peak(self)
    }

    fn span(&self) -> f64 {
        ElasticaShape::span(self)
    }

    fn max_slope(&self) -> f64 {
        self.max_angle()
    }
}

/// Solves the exact shape of `problem` from `warm` (a nearby exact shape), retrying from the
/// small-slope start when the warm start does not converge; `small` is the small-slope
/// solution of `problem` (the simulator's own), which seeds the contacts.
pub(crate) fn solve_exact(
    problem: &ShapeProblem,
    options: &ElasticaOptions,
    warm: Option<&ElasticaShape>,
    small: &Shape,
) -> Result<ElasticaShape> {
    match solve_elastica_seeded(problem, options, warm, Some(small)) {
        Err(_) if warm.is_some() => solve_elastica_seeded(problem, options, None, Some(small)),
        solved => solved,
    }
}

/// [`solve_exact`], or `None` where the elastica has no equilibrium it can settle on (an
/// [`Error::NonConvergence`] or [`Error::NoEquilibrium`]: e.g. a rod curled so far that it
/// would balance on one tip, an unstable equilibrium). The crawl then keeps the small-slope
/// shape for that solve, flagged: its reported fidelity is `small_slope` whatever its slope,
/// and [`crate::sim::CrawlCounters::exact_fallbacks`] counts it. Other errors are returned.
pub(crate) fn solve_exact_or_fall_back(
    problem: &ShapeProblem,
    options: &ElasticaOptions,
    warm: Option<&ElasticaShape>,
    small: &Shape,
) -> Result<Option<ElasticaShape>> {
    match solve_exact(problem, options, warm, small) {
        Ok(shape) => Ok(Some(shape)),
        Err(e @ (Error::NonConvergence(_) | Error::NoEquilibrium(_))) => {
            tracing::warn!(error = %e, "no exact shape: this solve keeps the small-slope one");
            Ok(None)
        }
        Err(e) => Err(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn option_values_round_trip_and_bad_ones_are_named() {
        for f in Fidelity::ALL {
            assert_eq!(Fidelity::parse(f.name()).unwrap(), f);
        }
        let e = Fidelity::parse("exactly").unwrap_err().to_string();
        assert!(e.contains("fidelity") && e.contains("exactly") && e.contains("small_slope"), "{e}");
        assert!(!Fidelity::Auto.solves_exactly(AUTO_SLOPE_THRESHOLD * 0.99));
        assert!(Fidelity::Auto.solves_exactly(AUTO_SLOPE_THRESHOLD));
        assert!(Fidelity::Auto.solves_exactly(f64::NAN), "an unknown slope is solved exactly");
    }
}
