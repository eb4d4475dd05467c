//! Which way is up in a model file: OBJ and glTF are Y-up; 3ds Max, CAD exports and scans are
//! often Z-up. A bare mesh is turned so that its up axis becomes +Y, keeping it right-handed,
//! before the camera frames it from its front (+Z).

use glam::{Affine3A, Mat3, Vec3};

/// A model's up axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum UpAxis {
    /// +Y (OBJ's and glTF's convention): nothing turns.
    #[default]
    Y,
    /// −Y.
    NegY,
    /// +Z (3ds Max, Blender's world, CAD): the model's −Y front ends facing +Z.
    Z,
    /// −Z.
    NegZ,
    /// +X.
    X,
    /// −X.
    NegX,
}

impl UpAxis {
    /// `y`, `-y`, `z`, `-z`, `x` or `-x` (`+` allowed, any case).
    pub fn parse(text: &str) -> Result<UpAxis, String> {
        Ok(
            match text.trim().trim_start_matches('+').to_ascii_lowercase().as_str() {
                "y" => UpAxis::Y,
                "-y" => UpAxis::NegY,
                "z" => UpAxis::Z,
                "-z" => UpAxis::NegZ,
                "x" => UpAxis::X,
                "-x" => UpAxis::NegX,
                _ => return Err(format!("'{text}' is not an axis: y, -y, z, -z, x or -x")),
            },
        )
    }

    /// The name `parse` reads.
    pub fn name(self) -> &'static str {
        match self {
            UpAxis::Y => "y",
            UpAxis::NegY => "-y",
            UpAxis::Z => "z",
            UpAxis::NegZ => "-z",
            UpAxis::X => "x",
            UpAxis::NegX => "-x",
        }
    }

    /// The rotation that takes this axis to +Y.
    pub fn to_y_up(self) -> Affine3A {
        // Columns: where +X, +Y and +Z go.
        let m = match self {
            UpAxis::Y => Mat3::IDENTITY,
            UpAxis::NegY => Mat3::from_cols(Vec3::X, -Vec3::Y, -Vec3::Z),
            UpAxis::Z => Mat3::from_cols(Vec3::X, -Vec3::Z, Vec3::Y),
            UpAxis::NegZ => Mat3::from_cols(Vec3::X, Vec3::Z, -Vec3::Y),
            UpAxis::X => Mat3::from_cols(Vec3::Y, -Vec3::X, Vec3::Z),
            UpAxis::NegX => Mat3::from_cols(-Vec3::Y, Vec3::X, Vec3::Z),
        };
        Affine3A::from_mat3(m)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_axis_turns_to_y_by_a_rotation() {
        for (name, axis, up) in [
            ("y", UpAxis::Y, Vec3::Y),
            ("-y", UpAxis::NegY, -Vec3::Y),
            ("+Z", UpAxis::Z, Vec3::Z),
            ("-z", UpAxis::NegZ, -Vec3::Z),
            ("x", UpAxis::X, Vec3::X),
            ("-X", UpAxis::NegX, -Vec3::X),
        ] {
            assert_eq!(UpAxis::parse(name), Ok(axis));
            let m = axis.to_y_up();
            assert_eq!(m.transform_vector3(up), Vec3::Y, "{name}");
            assert!((m.matrix3.determinant() - 1.0).abs() < 1e-6, "{name}: a rotation");
            assert_eq!(UpAxis::parse(axis.name()), Ok(axis));
        }
        // Z-up: the front (−Y, Blender's and 3ds Max's front view) faces the camera at +Z.
        assert_eq!(UpAxis::Z.to_y_up().transform_vector3(-Vec3::Y), Vec3::Z);
        assert!(UpAxis::parse("w").is_err());
    }
}
