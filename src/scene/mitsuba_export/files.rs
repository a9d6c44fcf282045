//! The files an exported scene refers to, written into one folder beside the XML: binary
//! PLY meshes (`ply-rs-bw`) and texture / environment images.
//!
//! Each is written so that photonlab's Mitsuba loader reads back exactly what was
//! written, and Mitsuba reads it the same way:
//! - PLY: one vertex per triangle corner (positions, and normals and texture coordinates
//!   where they matter), faces in the triangles' vertex order (the loader's winding is
//!   (p1 − p0) × (p2 − p0), photonlab's the same side). Mitsuba keeps a PLY's v, and
//!   photonlab stores t = 1 − v, so v = 1 − t is written.
//! - Images: row 0 of the file is the image's top (Mitsuba's v = 0), photonlab's last row.
//!   A texture whose texels are all exact decodes of 8-bit sRGB values (every PPM or PNG
//!   texture) is written as an sRGB PNG, bit-exact on reading back; any other as a linear
//!   OpenEXR.
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use glam::{Vec2, Vec3};
use ply_rs_bw::ply::{Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType, ScalarType};

use super::node::{Node, string};
use crate::film::Film;
use crate::scene::desc::{Texture, TextureFilter, TriangleDesc, WrapMode};
use crate::scene::texture_io::srgb_to_linear;

/// The folder of side files and what was written there.
pub struct Files {
    /// Where the files go.
    dir: PathBuf,
    /// The folder's name as the XML refers to it (relative to the XML).
    rel: String,
    /// Every file written, in order.
    pub written: Vec<PathBuf>,
    images: usize,
}

impl Files {
    pub fn new(xml: &Path) -> Files {
        let stem = xml.file_stem().map_or("scene".into(), |s| s.to_string_lossy().into_owned());
        let dir = xml.parent().unwrap_or(Path::new(".")).join(&stem);
        Files { dir, rel: stem, written: Vec::new(), images: 0 }
    }

    fn create(&mut self, name: &str) -> Result<(PathBuf, String)> {
        std::fs::create_dir_all(&self.dir).with_context(|| format!("creating {}", self.dir.display()))?;
        let path = self.dir.join(name);
        self.written.push(path.clone());
        Ok((path, format!("{}/{name}", self.rel)))
    }

    /// Writes `tris` as `name`.ply; `uv` and `normals` say which vertex properties to
    /// write. Returns the path the XML names.
    pub fn ply(&mut self, name: &str, tris: &[&TriangleDesc], uv: bool, normals: bool) -> Result<String> {
        let (path, rel) = self.create(&format!("{name}.ply"))?;
        let mut ply = Ply::<DefaultElement>::new();
        ply.header.encoding = Encoding::BinaryLittleEndian;
        let mut vertex = ElementDef::new("vertex".to_string());
        let mut names = vec!["x", "y", "z"];
        if normals {
            names.extend(["nx", "ny", "nz"]);
        }
        if uv {
            names.extend(["u", "v"]);
        }
        for n in &names {
            vertex.properties.add(PropertyDef::new(n.to_string(), PropertyType::Scalar(ScalarType::Float)));
        }
        ply.header.elements.add(vertex);
        let mut face = ElementDef::new("face".to_string());
        face.properties.add(PropertyDef::new("vertex_indices".to_string(), PropertyType::List(ScalarType::UChar, ScalarType::Int)));
        ply.header.elements.add(face);
        let mut vertices = Vec::with_capacity(tris.len() * 3);
        let mut faces = Vec::with_capacity(tris.len());
        for (k, t) in tris.iter().enumerate() {
            for c in 0..3 {
                let mut values = t.p[c].to_array().to_vec();
                if normals {
                    values.extend(t.normals.map_or([0.0; 3], |n| n[c].to_array()));
                }
                if uv {
                    let Vec2 { x: s, y: tt } = t.uv[c];
                    values.extend([s, 1.0 - tt]);
                }
                let mut e = DefaultElement::new();
                for (n, v) in names.iter().zip(values) {
                    e.insert(n.to_string(), Property::Float(v));
                }
                vertices.push(e);
            }
            let base = 3 * k as i32;
            let mut f = DefaultElement::new();
            f.insert("vertex_indices".to_string(), Property::ListInt(vec![base, base + 1, base + 2]));
            faces.push(f);
        }
        ply.payload.insert("vertex".to_string(), vertices);
        ply.payload.insert("face".to_string(), faces);
        let mut buf = Vec::new();
        ply_rs_bw::writer::Writer::new().write_ply(&mut buf, &mut ply).with_context(|| format!("encoding {}", path.display()))?;
        std::fs::write(&path, buf).with_context(|| format!("writing {}", path.display()))?;
        Ok(rel)
    }

    /// A `bitmap` texture element named `name` for `tex` with every texel times `scale`.
    pub fn bitmap(&mut self, name: &str, tex: &Texture, scale: f32) -> Result<Node> {
        let file = self.image(tex, scale)?;
        let s = &tex.sampling;
        let filter = match s.filter {
            TextureFilter::Nearest => "nearest",
            TextureFilter::Bilinear => "bilinear",
        };
        let wrap = match s.wrap {
            WrapMode::Repeat => "repeat",
            WrapMode::Clamp => "clamp",
            WrapMode::Mirror => "mirror",
        };
        let mut n = Node::plugin("texture", "bitmap")
            .attr("name", name)
            .child(string("filename", &file))
            .child(string("filter_type", filter))
            .child(string("wrap_mode", wrap));
        if let Some([a, b, c, d, e, f]) = s.uv_transform {
            // The loader's conjugation by t = 1 − v, inverted: photonlab's (s, t) map
            // [A B C; D E F] is Mitsuba's (u, v) map [A −B C+B; −D E 1−E−F].
            let m = [a, -b, c + b, 0.0, -d, e, 1.0 - e - f, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0];
            let value = m.iter().map(|&x| super::node::num(x)).collect::<Vec<_>>().join(" ");
            n = n.child(Node::new("transform").attr("name", "to_uv").child(Node::new("matrix").attr("value", value)));
        }
        Ok(n)
    }

    /// Writes an image file of `tex` × `scale` (see the module doc for the format) and
    /// returns the path the XML names.
    pub fn image(&mut self, tex: &Texture, scale: f32) -> Result<String> {
        self.images += 1;
        let (w, h) = (tex.width as usize, tex.height as usize);
        let texel = |x: usize, y_top: usize| tex.texels.get((h - 1 - y_top) * w + x).copied().unwrap_or(Vec3::ZERO) * scale;
        let srgb8: Option<Vec<u8>> = (0..h).flat_map(|y| (0..w).map(move |x| (x, y))).flat_map(|(x, y)| texel(x, y).to_array()).map(srgb8_exact).collect();
        match srgb8 {
            Some(bytes) => {
                let (path, rel) = self.create(&format!("image{}.png", self.images))?;
                let img = image::RgbImage::from_raw(tex.width, tex.height, bytes).context("texture size")?;
                img.save_with_format(&path, image::ImageFormat::Png).with_context(|| format!("writing {}", path.display()))?;
                Ok(rel)
            }
            None => {
                let (path, rel) = self.create(&format!("image{}.exr", self.images))?;
                let pixels = (0..h).flat_map(|y| (0..w).map(move |x| texel(x, y))).collect();
                crate::film::write_exr(&Film { width: tex.width, height: tex.height, pixels }, &path)?;
                Ok(rel)
            }
        }
    }
}

/// The 8-bit sRGB code whose exact decode is `x`, if there is one.
fn srgb8_exact(x: f32) -> Option<u8> {
    // The decode is monotone: binary search, then check for equality.
    let (mut lo, mut hi) = (0u16, 255u16);
    while lo < hi {
        let mid = (lo + hi) / 2;
        if srgb_to_linear(mid as f32 / 255.0) < x { lo = mid + 1 } else { hi = mid }
    }
    (srgb_to_linear(lo as f32 / 255.0) == x).then_some(lo as u8)
}
