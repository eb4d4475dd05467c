//! The arbitrary output variables (AOVs) a render may record beside colour, by name.

use serde::{Deserialize, Serialize};

/// An arbitrary output variable: a per-pixel value of the primary ray through the pixel centre.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Aov {
    /// Distance along the (unit) primary ray to the first hit; `+inf` on a miss.
    Depth,
    /// World-space shading normal at the first hit, not flipped towards the viewer; 0 on a miss.
    Normal,
    /// Diffuse reflectance `kd` at the first hit (after the checker and `map_Kd`); 0 on a miss.
    Albedo,
}

impl Aov {
    /// Every AOV, in the order channels are written.
    pub const ALL: [Aov; 3] = [Aov::Depth, Aov::Normal, Aov::Albedo];

    /// The name used by `--aov`.
    pub fn name(self) -> &'static str {
        match self {
            Aov::Depth => "depth",
            Aov::Normal => "normal",
            Aov::Albedo => "albedo",
        }
    }
}

/// Which AOVs a film records; written as the list of their names.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(from = "Vec<Aov>", into = "Vec<Aov>")]
pub struct AovSet {
    /// Distance to the first hit (EXR channel `Z`).
    pub depth: bool,
    /// Shading normal (`N.X N.Y N.Z`).
    pub normal: bool,
    /// Diffuse reflectance (`albedo.R albedo.G albedo.B`).
    pub albedo: bool,
}

impl AovSet {
    /// No AOVs.
    pub const NONE: AovSet = AovSet {
        depth: false,
        normal: false,
        albedo: false,
    };
    /// Every AOV.
    pub const ALL: AovSet = AovSet {
        depth: true,
        normal: true,
        albedo: true,
    };

    /// The set of the AOVs listed.
    pub fn of(aovs: &[Aov]) -> AovSet {
        let mut s = AovSet::NONE;
        for a in aovs {
            s.insert(*a);
        }
        s
    }

    /// Adds one AOV to the set.
    pub fn insert(&mut self, a: Aov) {
        match a {
            Aov::Depth => self.depth = true,
            Aov::Normal => self.normal = true,
            Aov::Albedo => self.albedo = true,
        }
    }

    /// Whether the AOV is in the set.
    pub fn contains(&self, a: Aov) -> bool {
        match a {
            Aov::Depth => self.depth,
            Aov::Normal => self.normal,
            Aov::Albedo => self.albedo,
        }
    }

    /// Whether the set holds any AOV.
    pub fn any(&self) -> bool {
        self.depth || self.normal || self.albedo
    }

    /// The AOVs in the set, in a fixed order.
    pub fn iter(&self) -> impl Iterator<Item = Aov> + '_ {
        Aov::ALL.into_iter().filter(|a| self.contains(*a))
    }
}

impl From<Vec<Aov>> for AovSet {
    fn from(list: Vec<Aov>) -> Self {
        AovSet::of(&list)
    }
}

impl From<AovSet> for Vec<Aov> {
    fn from(set: AovSet) -> Self {
        set.iter().collect()
    }
}
