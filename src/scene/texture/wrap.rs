//! What a lookup does past an image's edges, along one axis.

/// What a texture lookup does with a coordinate outside [0, 1], along one axis.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Wrap {
    /// The image repeats (MTL's default, glTF's `REPEAT`).
    #[default]
    Repeat,
    /// The edge texel continues (MTL `-clamp on`, glTF `CLAMP_TO_EDGE`).
    Clamp,
    /// The image repeats mirrored every other time (glTF `MIRRORED_REPEAT`).
    Mirror,
}

impl Wrap {
    /// `x` (in image widths) moved by whole periods towards [0, 1] (for `Mirror`, [0, 2)), so
    /// texel coordinates stay small and exact; what lies outside is left to [`Wrap::texel`].
    #[inline]
    pub fn fold(self, x: f32) -> f32 {
        match self {
            Wrap::Clamp => x.clamp(-1.0, 2.0),
            Wrap::Repeat => x - x.floor(),
            Wrap::Mirror => x - 2.0 * (0.5 * x).floor(),
        }
    }

    /// The stored texel that integer texel coordinate `i` shows, of `n` along the axis.
    #[inline]
    pub fn texel(self, i: i64, n: u32) -> usize {
        let n = n as i64;
        (match self {
            Wrap::Repeat => i.rem_euclid(n),
            Wrap::Clamp => i.clamp(0, n - 1),
            Wrap::Mirror => {
                let j = i.rem_euclid(2 * n);
                if j < n {
                    j
                } else {
                    2 * n - 1 - j
                }
            }
        }) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texels_past_the_edges() {
        assert_eq!(Wrap::Repeat.texel(-1, 4), 3);
        assert_eq!(Wrap::Repeat.texel(9, 4), 1);
        assert_eq!(Wrap::Clamp.texel(-3, 4), 0);
        assert_eq!(Wrap::Clamp.texel(7, 4), 3);
        // Mirrored: 4 5 6 7 show 3 2 1 0; -1 shows 0.
        assert_eq!(
            [4, 5, 6, 7, -1, 8].map(|i| Wrap::Mirror.texel(i, 4)),
            [3, 2, 1, 0, 0, 0]
        );
    }
}
