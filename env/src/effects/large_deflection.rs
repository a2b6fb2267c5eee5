//! `large_deflection`: the small-slope beam theory foreshortens and heightens steep arches
//! differently from the geometrically exact elastica. The prediction blends the two,
//! `y = (1 − ε) y_small + ε y_elastica`: ε = 1 is the exact geometry.

use super::{info, Channel, Effect, EffectInfo, ParamInfo};

/// Blend towards the elastica.
#[derive(Debug)]
pub struct LargeDeflection {
    info: EffectInfo,
}

impl LargeDeflection {
    /// The effect with parameter `blend` (ε).
    pub fn new() -> LargeDeflection {
        LargeDeflection {
            info: info(
                "large_deflection",
                "the geometrically exact (elastica) shape instead of the small-slope one, by a blend ε",
                vec![ParamInfo::new("blend", "1", (0.0, 1.5), 1.0)],
                &[],
                &[Channel::Geometry],
                &["voltage_nonlinearity", "camera"],
                "equal voltages on 1 vs 3 adjacent actuators (slope, not voltage, drives the error)",
            ),
        }
    }
}

impl Default for LargeDeflection {
    fn default() -> Self {
        Self::new()
    }
}

impl Effect for LargeDeflection {
    fn info(&self) -> &EffectInfo {
        &self.info
    }

    fn elastica_weight(&self, p: &[f64]) -> f64 {
        p[0]
    }
}
