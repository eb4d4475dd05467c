use glam::Vec3;

/// A ray `P(t) = origin + t·dir`. `dir` need not be unit length; `t` is in units of `dir`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts.
    pub origin: Vec3,
    /// Its direction (any length).
    pub dir: Vec3,
}

impl Ray {
    /// A ray from `origin` along `dir`.
    pub fn new(origin: Vec3, dir: Vec3) -> Self {
        Self { origin, dir }
    }

    /// The point at parameter `t`.
    pub fn at(&self, t: f32) -> Vec3 {
        self.origin + t * self.dir
    }
}

/// What a backend knows about a closest hit. Materials and shading normals are looked up by the
/// integrator from the scene by `geom_id`/`prim_id`, so both backends feed the same shading code.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    /// The ray parameter of the hit, in units of `dir`.
    pub t: f32,
    /// The object hit: an index into `Scene::objects`.
    pub geom_id: u32,
    /// The triangle hit within a mesh (0 for analytic shapes).
    pub prim_id: u32,
    /// Barycentrics in Embree's convention: `p = (1-u-v)·v0 + u·v1 + v·v2`. Zero for analytic shapes.
    pub u: f32,
    /// The second barycentric coordinate (see `u`).
    pub v: f32,
    /// Geometric normal, of no particular length: what the backend computes anyway (Embree's
    /// `Ng`; for triangles `(v1-v0)×(v2-v0)`, outward for spheres). Normalising it costs a
    /// square root and a division per ray that not every query needs; [`Hit::normal`] does it.
    pub ng: Vec3,
}

impl Hit {
    /// The unit geometric normal (zero for a degenerate triangle).
    #[inline]
    pub fn normal(&self) -> Vec3 {
        self.ng.normalize_or_zero()
    }
}
