//! A plugin element's parameters (`<float name=...>`, `<rgb>`, `<spectrum>`, `<point>`,
//! `<transform>`, nested and referenced objects...), read by name. Every parameter a
//! plugin does not read is an error naming what it does read ([`Obj::finish`]), so no
//! part of a file is dropped unseen.
use std::cell::RefCell;
use std::collections::HashMap;

use anyhow::Result;
use glam::{Mat4, Vec3};

use super::error::Loc;
use super::xml::{Attr, Element};

/// The numbers of an attribute value, separated by commas and/or whitespace.
pub fn numbers(a: &Attr) -> Result<Vec<f32>> {
    a.value
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| match t.parse::<f32>() {
            Ok(x) if x.is_finite() => Ok(x),
            Ok(_) => Err(a.loc.error(format!("`{}`: `{t}` is not a finite number", a.name))),
            Err(_) => Err(a.loc.error(format!("`{}`: expected a number, found `{t}`", a.name))),
        })
        .collect()
}

/// Three numbers (`"x, y, z"`).
pub fn vector3(a: &Attr) -> Result<Vec3> {
    match numbers(a)?[..] {
        [x, y, z] => Ok(Vec3::new(x, y, z)),
        ref n => Err(a.loc.error(format!("`{}` takes three numbers (x, y, z), found {}", a.name, n.len()))),
    }
}

/// Every element with an `id`, for `<ref id="..."/>`.
pub type Ids<'a> = HashMap<String, &'a Element>;

/// Collects the ids of the whole tree; a second element with the same id is an error.
pub fn collect_ids<'a>(root: &'a Element, ids: &mut Ids<'a>) -> Result<()> {
    for c in &root.children {
        if let Some(id) = c.attr("id").filter(|_| c.tag != "ref") {
            if let Some(first) = ids.insert(id.value.clone(), c) {
                return Err(id.loc.error(format!("id `{}` is already used at {}", id.value, first.loc.short())));
            }
        }
        collect_ids(c, ids)?;
    }
    Ok(())
}

/// The object tags (plugin kinds) a scene may nest.
const OBJECT_TAGS: &[&str] = &["bsdf", "texture", "shape", "emitter", "sensor", "film", "sampler", "rfilter", "integrator", "medium", "phase", "volume"];

/// One plugin element, its parameters consumed as they are read.
pub struct Obj<'a> {
    pub el: &'a Element,
    /// The plugin's `type` attribute.
    pub ty: &'a str,
    ids: &'a Ids<'a>,
    used: RefCell<Vec<bool>>,
    /// The parameter names asked for, for the error listing what the plugin reads.
    asked: RefCell<Vec<&'static str>>,
}

/// A value that may be a constant colour or a texture element.
pub enum Spectrum<'a> {
    Color(Vec3),
    Texture(&'a Element),
}

impl<'a> Obj<'a> {
    pub fn new(el: &'a Element, ids: &'a Ids<'a>) -> Result<Obj<'a>> {
        el.only_attrs(&["type", "id", "name"])?;
        let ty = el.required("type")?.value.as_str();
        Ok(Obj { el, ty, ids, used: RefCell::new(vec![false; el.children.len()]), asked: RefCell::new(Vec::new()) })
    }

    pub fn loc(&self) -> &Loc {
        &self.el.loc
    }

    /// `kind type` for messages, e.g. "bsdf `diffuse`".
    pub fn what(&self) -> String {
        format!("{} `{}`", self.el.tag, self.ty)
    }

    /// The child element carrying parameter `name` (marked as read).
    pub fn param(&self, name: &'static str) -> Result<Option<&'a Element>> {
        self.asked.borrow_mut().push(name);
        let mut found: Option<(usize, &'a Element)> = None;
        for (i, c) in self.el.children.iter().enumerate() {
            if c.attr("name").is_some_and(|n| n.value == name) {
                if let Some((_, first)) = found {
                    return Err(c.loc.error(format!("{}: parameter `{name}` given twice (first at {})", self.what(), first.loc.short())));
                }
                found = Some((i, c));
            }
        }
        Ok(found.map(|(i, c)| {
            self.used.borrow_mut()[i] = true;
            c
        }))
    }

    fn value_attr(el: &'a Element) -> Result<&'a Attr> {
        el.required("value")
    }

    fn expect(&self, el: &Element, name: &str, tags: &[&str]) -> Result<()> {
        if tags.contains(&el.tag.as_str()) {
            Ok(())
        } else {
            Err(el.loc.error(format!("{}: parameter `{name}` is a <{}>, expected <{}>", self.what(), el.tag, tags.join("> or <"))))
        }
    }

    pub fn float(&self, name: &'static str) -> Result<Option<f32>> {
        let Some(el) = self.param(name)? else { return Ok(None) };
        self.expect(el, name, &["float", "integer"])?;
        el.only_attrs(&["name", "value"])?;
        let a = Self::value_attr(el)?;
        match numbers(a)?[..] {
            [x] => Ok(Some(x)),
            ref n => Err(a.loc.error(format!("`{name}` takes one number, found {}", n.len()))),
        }
    }

    pub fn int(&self, name: &'static str) -> Result<Option<i64>> {
        let Some(el) = self.param(name)? else { return Ok(None) };
        self.expect(el, name, &["integer"])?;
        el.only_attrs(&["name", "value"])?;
        let a = Self::value_attr(el)?;
        a.value.trim().parse::<i64>().map(Some).map_err(|_| a.loc.error(format!("`{name}`: expected an integer, found `{}`", a.value)))
    }

    pub fn boolean(&self, name: &'static str) -> Result<Option<bool>> {
        let Some(el) = self.param(name)? else { return Ok(None) };
        self.expect(el, name, &["boolean"])?;
        el.only_attrs(&["name", "value"])?;
        let a = Self::value_attr(el)?;
        match a.value.trim().to_ascii_lowercase().as_str() {
            "true" => Ok(Some(true)),
            "false" => Ok(Some(false)),
            v => Err(a.loc.error(format!("`{name}`: expected true or false, found `{v}`"))),
        }
    }

    pub fn string(&self, name: &'static str) -> Result<Option<&'a Attr>> {
        let Some(el) = self.param(name)? else { return Ok(None) };
        self.expect(el, name, &["string"])?;
        el.only_attrs(&["name", "value"])?;
        Self::value_attr(el).map(Some)
    }

    pub fn point(&self, name: &'static str) -> Result<Option<Vec3>> {
        let Some(el) = self.param(name)? else { return Ok(None) };
        self.expect(el, name, &["point", "vector"])?;
        el.only_attrs(&["name", "value", "x", "y", "z"])?;
        if let Some(v) = el.attr("value") {
            return vector3(v).map(Some);
        }
        let c = |k: &str| -> Result<f32> {
            match el.attr(k) {
                Some(a) => match numbers(a)?[..] {
                    [x] => Ok(x),
                    _ => Err(a.loc.error(format!("`{k}` takes one number"))),
                },
                None => Ok(0.0),
            }
        };
        Ok(Some(Vec3::new(c("x")?, c("y")?, c("z")?)))
    }

    pub fn transform(&self, name: &'static str) -> Result<Option<Mat4>> {
        let Some(el) = self.param(name)? else { return Ok(None) };
        self.expect(el, name, &["transform"])?;
        super::transform::parse_transform(el).map(Some)
    }

    /// A colour parameter: `<rgb>`, `<spectrum value="x">` (uniform), `<float>`, or a
    /// texture (nested `<texture name=...>` or `<ref name=... id=...>`).
    pub fn spectrum(&self, name: &'static str) -> Result<Option<Spectrum<'a>>> {
        let Some(el) = self.param(name)? else { return Ok(None) };
        match el.tag.as_str() {
            "rgb" => {
                el.only_attrs(&["name", "value"])?;
                let a = Self::value_attr(el)?;
                match numbers(a)?[..] {
                    [x] => Ok(Some(Spectrum::Color(Vec3::splat(x)))),
                    [r, g, b] => Ok(Some(Spectrum::Color(Vec3::new(r, g, b)))),
                    ref n => Err(a.loc.error(format!("<rgb value>: three numbers (r, g, b) or one, found {}", n.len()))),
                }
            }
            "float" | "integer" => Ok(self.float(name)?.map(|x| Spectrum::Color(Vec3::splat(x)))),
            "spectrum" => {
                el.only_attrs(&["name", "value"])?;
                let a = Self::value_attr(el)?;
                if a.value.contains(':') {
                    return Err(a.loc.error(
                        "a spectrum as wavelength:value pairs is not read (photonlab renders in RGB): give the colour as <rgb name=... value=\"r, g, b\"/>",
                    ));
                }
                match numbers(a)?[..] {
                    [x] => Ok(Some(Spectrum::Color(Vec3::splat(x)))),
                    ref n => Err(a.loc.error(format!("<spectrum value>: one number (a uniform spectrum), found {}", n.len()))),
                }
            }
            "texture" | "ref" => Ok(Some(Spectrum::Texture(self.resolve(el, "texture")?))),
            other => Err(el.loc.error(format!("{}: parameter `{name}` is a <{other}>, expected <rgb>, <spectrum>, <float> or a texture", self.what()))),
        }
    }

    /// A colour parameter that may not be a texture.
    pub fn color(&self, name: &'static str) -> Result<Option<Vec3>> {
        match self.spectrum(name)? {
            None => Ok(None),
            Some(Spectrum::Color(c)) => Ok(Some(c)),
            Some(Spectrum::Texture(t)) => Err(t.loc.error(format!("{}: `{name}` must be a constant colour here (a texture is not supported)", self.what()))),
        }
    }

    /// A `<ref>` resolved to its element (of tag `tag`), or the element itself.
    pub fn resolve(&self, el: &'a Element, tag: &str) -> Result<&'a Element> {
        let target = if el.tag == "ref" {
            el.only_attrs(&["id", "name"])?;
            let id = el.required("id")?;
            *self.ids.get(&id.value).ok_or_else(|| id.loc.error(format!("<ref id=\"{}\">: no element has this id", id.value)))?
        } else {
            el
        };
        if target.tag != tag {
            return Err(el.loc.error(format!("{}: expected a <{tag}> here, found <{}>", self.what(), target.tag)));
        }
        Ok(target)
    }

    /// The nested objects (and `<ref>`s) of kind `tag` not read as a parameter yet,
    /// resolved, in document order (a nested object's `name` is only a label).
    pub fn children(&self, tag: &str) -> Result<Vec<&'a Element>> {
        let mut out = Vec::new();
        for (i, c) in self.el.children.iter().enumerate() {
            if self.used.borrow()[i] {
                continue;
            }
            let target = if c.tag == "ref" {
                let id = c.required("id")?;
                let t = *self.ids.get(&id.value).ok_or_else(|| id.loc.error(format!("<ref id=\"{}\">: no element has this id", id.value)))?;
                if t.tag != tag {
                    continue;
                }
                t
            } else if c.tag == tag {
                c
            } else {
                continue;
            };
            self.used.borrow_mut()[i] = true;
            out.push(target);
        }
        Ok(out)
    }

    /// At most one unnamed nested object of kind `tag`.
    pub fn child(&self, tag: &str) -> Result<Option<&'a Element>> {
        let c = self.children(tag)?;
        if c.len() > 1 {
            return Err(c[1].loc.error(format!("{}: more than one <{tag}>", self.what())));
        }
        Ok(c.first().copied())
    }

    /// Fails on the first parameter or nested element nobody read.
    pub fn finish(&self) -> Result<()> {
        let used = self.used.borrow();
        for (i, c) in self.el.children.iter().enumerate() {
            if used[i] {
                continue;
            }
            let mut asked = self.asked.borrow().clone();
            asked.sort_unstable();
            asked.dedup();
            let reads = if asked.is_empty() { "no parameters".to_string() } else { asked.join(", ") };
            return Err(match c.attr("name") {
                Some(n) => c.loc.error(format!("{}: parameter `{}` is not supported (photonlab reads: {reads})", self.what(), n.value)),
                None if OBJECT_TAGS.contains(&c.tag.as_str()) || c.tag == "ref" => {
                    c.loc.error(format!("{}: a nested <{}> has no meaning here and is not supported", self.what(), c.tag))
                }
                None => c.loc.error(format!("{}: unexpected <{}> (photonlab reads: {reads})", self.what(), c.tag)),
            });
        }
        Ok(())
    }
}
