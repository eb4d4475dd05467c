//! `[[animation.camera]]` keyframes and `[animation] turntable`.

use super::*;

pub(super) fn animation(doc: &Doc, a: &AnimationDesc, scene: &Scene) -> Result<Animation> {
    let still = scene.camera();
    match (&a.turntable, a.camera.is_empty()) {
        (Some(t), true) => {
            let d = t.get_ref();
            if d.frames == 0 {
                return Err(doc.at(t, "a turntable needs at least 1 frame"));
            }
            let axis = Vec3::from(d.axis.unwrap_or([0.0, 1.0, 0.0]));
            if !axis.is_finite() || axis == Vec3::ZERO {
                return Err(doc.at(
                    t,
                    format!("turntable axis must be a finite direction, got {}", show(axis)),
                ));
            }
            let b = scene.geometry_bounds();
            let center = if b.is_empty() { still.look_at } else { b.center() };
            Ok(Animation::Turntable {
                frames: d.frames,
                axis: axis.normalize(),
                center,
                camera: still,
            })
        }
        (Some(t), false) => Err(doc.at(t, "[animation] has both keyframes and a turntable; choose one")),
        (None, true) => Err(Error::InvalidInput(
            "[animation] needs [[animation.camera]] keyframes or a turntable".into(),
        )),
        (None, false) => {
            let mut keys: Vec<CameraKey> = Vec::new();
            for k in &a.camera {
                let d = k.get_ref();
                let v3 = |v: &Option<Spanned<[f32; 3]>>, what: &str, or: Vec3| match v {
                    Some(v) => doc.finite3(v, what),
                    None => Ok(or),
                };
                let camera = Camera {
                    position: v3(&d.position, "keyframe position", still.position)?,
                    look_at: v3(&d.look_at, "keyframe look_at", still.look_at)?,
                    up: v3(&d.up, "keyframe up", still.up)?,
                    fov: match &d.fov {
                        Some(f) => doc.number(f, "keyframe fov")?,
                        None => still.fov,
                    },
                };
                camera
                    .validate()
                    .map_err(|e| doc.at(k, format!("keyframe at frame {}: {e}", d.frame)))?;
                if keys.iter().any(|x| x.frame == d.frame) {
                    return Err(doc.at(k, format!("two keyframes at frame {}", d.frame)));
                }
                keys.push(CameraKey { frame: d.frame, camera });
            }
            keys.sort_by_key(|k| k.frame);
            Ok(Animation::Keys(keys))
        }
    }
}
