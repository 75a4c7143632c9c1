//! PLY meshes: the same pentagon with normals and texture coordinates as an
//! OBJ, an ASCII PLY and binary PLYs of both byte orders gives the same mesh
//! (positions, normals, uvs, the fan's triangles) and the same pixels, from a
//! TOML `obj` shape and from Mitsuba XML's `ply`; a face naming a missing
//! vertex and a truncated file are errors naming the file.

mod common;

use std::path::Path;

use common::builder::SceneBuilder;
use common::scenes::render_film;
use common::*;
use rendeq::scene::load_scene;

const P: [[f32; 3]; 5] = [
    [-1.0, 0.0, -1.0],
    [1.0, 0.0, -1.0],
    [1.5, 0.0, 0.5],
    [0.0, 0.0, 1.5],
    [-1.5, 0.0, 0.5],
];

fn normal(i: usize) -> [f32; 3] {
    let t = 0.1 * i as f32;
    let l = (1.0 + t * t).sqrt();
    [t / l, 1.0 / l, 0.0]
}

fn uv(i: usize) -> [f32; 2] {
    [0.2 * i as f32, 1.0 - 0.15 * i as f32]
}

fn obj() -> String {
    let mut s = String::new();
    for (i, p) in P.iter().enumerate() {
        let (n, t) = (normal(i), uv(i));
        s += &format!(
            "v {} {} {}\nvn {} {} {}\nvt {} {}\n",
            p[0], p[1], p[2], n[0], n[1], n[2], t[0], t[1]
        );
    }
    // the face of FACE, one-based
    s + "f 1/1/1 5/5/5 4/4/4 3/3/3 2/2/2\n"
}

fn header(format: &str) -> String {
    format!(
        "ply\nformat {format} 1.0\ncomment the pentagon\nelement vertex 5\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty float u\nproperty float v\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
    )
}

const FACE: [u32; 5] = [0, 4, 3, 2, 1];

fn ascii_ply() -> Vec<u8> {
    let mut s = header("ascii");
    for (i, p) in P.iter().enumerate() {
        let (n, t) = (normal(i), uv(i));
        s += &format!(
            "{} {} {} {} {} {} {} {}\n",
            p[0], p[1], p[2], n[0], n[1], n[2], t[0], t[1]
        );
    }
    s += "5 0 4 3 2 1\n";
    s.into_bytes()
}

fn binary_ply(big: bool) -> Vec<u8> {
    let mut b = header(if big {
        "binary_big_endian"
    } else {
        "binary_little_endian"
    })
    .into_bytes();
    let f = |b: &mut Vec<u8>, x: f32| {
        b.extend(if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        })
    };
    for (i, p) in P.iter().enumerate() {
        let (n, t) = (normal(i), uv(i));
        for x in p.iter().chain(&n).chain(&t) {
            f(&mut b, *x);
        }
    }
    b.push(5);
    for i in FACE {
        b.extend(if big {
            (i as i32).to_be_bytes()
        } else {
            (i as i32).to_le_bytes()
        });
    }
    b
}

fn scene(dir: &Path, mesh: &str) -> std::path::PathBuf {
    SceneBuilder::camera([0.3, 3.0, 2.0], [0.0, 0.0, 0.0], 50.0, [24, 16])
        .spp_depth(8, 3)
        .lambert("grey", [0.6, 0.6, 0.6])
        .emitter("lamp", [3.0, 3.0, 3.0])
        .obj(mesh, Some("grey"))
        .quad([-0.5, 2.0, -0.5], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], "lamp")
        .constant_sky([0.1, 0.1, 0.1])
        .write(dir, &format!("{mesh}.toml"))
}

/// Each triangle's corners: position, normal, uv.
fn corners(m: &rendeq::scene::Mesh) -> Vec<(glam::Vec3, glam::Vec3, glam::Vec2)> {
    m.indices
        .iter()
        .flatten()
        .map(|&i| {
            (
                m.positions[i as usize],
                m.normals[i as usize],
                m.uvs[i as usize],
            )
        })
        .collect()
}

#[test]
fn ply_files_give_the_obj_mesh_and_its_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("p.obj"), obj()).unwrap();
    std::fs::write(d.join("ascii.ply"), ascii_ply()).unwrap();
    std::fs::write(d.join("little.ply"), binary_ply(false)).unwrap();
    std::fs::write(d.join("big.ply"), binary_ply(true)).unwrap();
    let want = load_scene(scene(d, "p.obj")).unwrap();
    let want_film = render_film(&want);
    for ply in ["ascii.ply", "little.ply", "big.ply"] {
        let got = load_scene(scene(d, ply)).unwrap();
        // the triangles corner by corner (tobj numbers the OBJ's vertices
        // in the order the face uses them)
        assert_eq!(corners(&want.meshes[0]), corners(&got.meshes[0]), "{ply}");
        assert!(
            render_film(&got).pixels == want_film.pixels,
            "{ply}: other pixels"
        );
    }
    // Mitsuba XML's ply shape reads the same file
    let xml = write_file(
        d,
        "s.xml",
        r#"<scene version="3.0.0">
    <sensor type="perspective"><float name="fov" value="50"/>
        <film type="hdrfilm"><integer name="width" value="8"/><integer name="height" value="8"/><rfilter type="box"/></film>
        <transform name="to_world"><lookat origin="0, 3, 2" target="0, 0, 0"/></transform>
    </sensor>
    <shape type="ply"><string name="filename" value="little.ply"/><bsdf type="diffuse"/></shape>
</scene>
"#,
    );
    let s = load_scene(&xml).unwrap();
    assert_eq!(corners(&s.meshes[0]), corners(&want.meshes[0]));
}

#[test]
fn broken_ply_files_are_errors_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut bad = ascii_ply();
    let n = bad.len();
    bad.truncate(n - 3);
    bad.extend(b" 9\n");
    for (name, bytes, want) in [
        ("index.ply", bad, "a face names vertex 9, of 5 vertices"),
        (
            "short.ply",
            {
                let b = binary_ply(false);
                b[..b.len() - 10].to_vec()
            },
            "the data ends early",
        ),
        ("text.ply", b"solid cube\n".to_vec(), "no end_header line"),
    ] {
        std::fs::write(d.join(name), bytes).unwrap();
        let e = format!("{:#}", load_scene(scene(d, name)).unwrap_err());
        assert!(e.contains(name) && e.contains(want), "{name}: {e}");
    }
}
