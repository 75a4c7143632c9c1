//! `smooth_normals = true` on an OBJ shape: angle-weighted vertex normals
//! (Thürmer and Wüthrich 1998), and one parse for an OBJ placed many times.

mod common;

use common::builder::{Raw, SceneBuilder};
use glam::Vec3;
use rendeq::scene::{angle_weighted_normals, parse_scene};

/// A unit cube of 8 shared vertices and 12 triangles, wound outwards, with
/// the diagonals of its faces running different ways.
const CUBE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
f 1 4 3\nf 1 3 2\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 4 8 7\nf 4 7 3\nf 1 5 8\nf 1 8 4\nf 2 3 7\nf 2 7 6\n";

#[test]
fn a_cube_corner_gets_the_diagonal_whatever_the_triangulation() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cube.obj"), CUBE).unwrap();
    let text = SceneBuilder::camera([3.0; 3], [0.5; 3], 40.0, [8, 8])
        .material("lambert", "m")
        .obj("cube.obj", Some("m"))
        .set("smooth_normals", true)
        .obj("cube.obj", Some("m"))
        .set("transform", Raw("{ translate = [2, 0, 0] }"))
        .text();
    let scene = parse_scene(&text, &dir.path().join("s.toml"), dir.path()).unwrap();
    assert_eq!(scene.meshes.len(), 2, "one mesh per shape, from one parse");
    let smooth = &scene.meshes[0];
    assert_eq!(smooth.normals.len(), 8);
    for (p, n) in smooth.positions.iter().zip(&smooth.normals) {
        // each corner sees three faces at 90 degrees each: the diagonal exactly
        let want = (*p - Vec3::splat(0.5)).normalize();
        assert!((*n - want).length() < 1e-6, "vertex {p}: {n} vs {want}");
    }
    assert!(
        scene.meshes[1].normals.is_empty(),
        "the flat copy keeps no normals"
    );
}

#[test]
fn angle_weights_make_normals_independent_of_how_a_face_is_split() {
    // two unit squares meeting at a right angle along an edge; vertex 0 is in
    // both triangles of the z = 0 square but in one of the y = 0 square's:
    // area weights (1 against 1/2) would tilt its normal, angle weights (90
    // degrees on each side) do not
    let p = [
        Vec3::ZERO,
        Vec3::X,
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::Y,
        Vec3::new(0.0, 0.0, -1.0),
        Vec3::new(1.0, 0.0, -1.0),
    ];
    // the z = 0 square (normal +z), and the y = 0 square (normal -y) split
    // along its diagonal 4-1
    let fan = [[0, 1, 2], [0, 2, 3]];
    let side = [[0, 4, 1], [4, 5, 1]];
    let n = angle_weighted_normals(&p, &[fan[0], fan[1], side[0], side[1]]);
    let want = Vec3::new(0.0, -1.0, 1.0).normalize();
    assert!((n[0] - want).length() < 1e-6, "{}", n[0]);
    // an unused vertex gets a unit normal, never zero
    let n = angle_weighted_normals(&[Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z], &[[0, 1, 2]]);
    assert_eq!(n[3], Vec3::Y);
    assert_eq!(n[0], Vec3::Z);
}
