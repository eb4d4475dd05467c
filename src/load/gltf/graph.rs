//! The node hierarchy walked: each node's TRS or matrix composed down from its scene's roots,
//! and what hangs on it (meshes, cameras, lights) collected with its world transform. The walk
//! keeps its own stack, so a deep hierarchy cannot overflow the thread's, and refuses a node
//! that is its own ancestor.

use super::file::describe;
use glam::{Affine3A, Mat4};

/// What a scene's nodes place, in the order the walk meets them.
#[derive(Default)]
pub struct Placements {
    /// `(mesh index, node index, world transform)`.
    pub meshes: Vec<(usize, usize, Affine3A)>,
    /// `(camera index, node index, world transform)`.
    pub cameras: Vec<(usize, usize, Affine3A)>,
    /// `(light index, node index, world transform)`.
    pub lights: Vec<(usize, usize, Affine3A)>,
    /// Nodes skipped because their transform is singular or not finite (scale 0 hides a node).
    pub singular: Vec<usize>,
}

/// Which roots the walk starts from: scene `index` (or the default scene, else the first);
/// a file without scenes shows every node that is no other's child.
pub fn roots(document: &gltf::Document, index: Option<usize>) -> Result<Vec<usize>, String> {
    let count = document.scenes().len();
    if let Some(i) = index {
        return match document.scenes().nth(i) {
            Some(s) => Ok(s.nodes().map(|n| n.index()).collect()),
            None if count == 0 => Err(format!("has no scenes, so --gltf-scene {i} names none")),
            None => Err(format!(
                "has {count} scene{}; --gltf-scene takes 0 to {}, got {i}",
                if count == 1 { "" } else { "s" },
                count - 1
            )),
        };
    }
    if let Some(s) = document.default_scene().or_else(|| document.scenes().next()) {
        return Ok(s.nodes().map(|n| n.index()).collect());
    }
    let mut child = vec![false; document.nodes().len()];
    for n in document.nodes() {
        for c in n.children() {
            child[c.index()] = true;
        }
    }
    Ok((0..child.len()).filter(|&i| !child[i]).collect())
}

/// Walks the hierarchy under `roots`, `to_world` mapping the file's world into the scene's.
pub fn walk(document: &gltf::Document, roots: &[usize], to_world: Affine3A) -> Result<Placements, String> {
    let nodes: Vec<gltf::Node> = document.nodes().collect();
    let mut out = Placements::default();
    // (node, parent's transform, depth); `on_path[i]` marks the nodes above the one visited.
    let mut stack: Vec<(usize, Affine3A, usize)> = roots.iter().rev().map(|&r| (r, to_world, 0)).collect();
    let mut path: Vec<usize> = Vec::new();
    let mut on_path = vec![false; nodes.len()];
    let mut visits = 0usize;
    while let Some((i, parent, depth)) = stack.pop() {
        while path.len() > depth {
            let left = path.pop().expect("path is as deep as the depth");
            on_path[left] = false;
        }
        let Some(node) = nodes.get(i) else {
            return Err(format!("a scene names node {i}, past its {} nodes", nodes.len()));
        };
        if on_path[i] {
            return Err(format!(
                "{} is its own ancestor (the node graph has a cycle)",
                describe("node", i, node.name())
            ));
        }
        visits += 1;
        if visits > 64 * nodes.len().max(1) {
            return Err("its node graph reaches nodes through too many parents (a node may have one)".into());
        }
        let world = parent * local_transform(node);
        let usable =
            world.matrix3.is_finite() && world.translation.is_finite() && world.matrix3.determinant().is_normal();
        if !usable {
            out.singular.push(i);
            continue;
        }
        if let Some(m) = node.mesh() {
            out.meshes.push((m.index(), i, world));
        }
        if let Some(c) = node.camera() {
            out.cameras.push((c.index(), i, world));
        }
        if let Some(l) = node.light() {
            out.lights.push((l.index(), i, world));
        }
        path.push(i);
        on_path[i] = true;
        for c in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((c.index(), world, depth + 1));
        }
    }
    Ok(out)
}

/// A node's transform in its parent's space: its matrix, or translation · rotation · scale.
fn local_transform(node: &gltf::Node) -> Affine3A {
    let m = Mat4::from_cols_array_2d(&node.transform().matrix());
    Affine3A::from_mat4(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn document(json: &str) -> gltf::Document {
        gltf::Document::from_json(gltf::json::Root::from_slice(json.as_bytes()).unwrap()).unwrap()
    }

    #[test]
    fn transforms_compose_down_the_hierarchy_and_cycles_are_refused() {
        let d = document(
            r#"{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],
            "nodes":[{"translation":[1,0,0],"children":[1]},{"scale":[2,2,2],"camera":0}],
            "cameras":[{"type":"perspective","perspective":{"yfov":0.8,"znear":0.1}}]}"#,
        );
        let p = walk(&d, &roots(&d, None).unwrap(), Affine3A::IDENTITY).unwrap();
        let (_, node, m) = p.cameras[0];
        assert_eq!(node, 1);
        assert_eq!(m.transform_point3(glam::Vec3::X), glam::Vec3::new(3.0, 0.0, 0.0));
        let cyclic = document(
            r#"{"asset":{"version":"2.0"},"scenes":[{"nodes":[0]}],
            "nodes":[{"children":[1]},{"children":[0]}]}"#,
        );
        let e = walk(&cyclic, &[0], Affine3A::IDENTITY).err().unwrap();
        assert!(e.contains("node 0 is its own ancestor"), "{e}");
        assert!(roots(&cyclic, Some(3)).unwrap_err().contains("takes 0 to 0, got 3"));
    }
}
