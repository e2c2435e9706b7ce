//! Maps: map declarations, their features and map_server files (YAML + PGM), lowered to
//! [`ir::MapDecl`]; poses checked against the map.

use super::*;

impl<'a> Checker<'a> {
    pub(super) fn map(&mut self, low: &mut Lowering<'_>, name: &str) -> Option<ir::MapDecl> {
        if let Some(m) = low.maps.get(name) {
            return m.clone();
        }
        let def = *low.defs.maps.get(name)?;
        let decl = self.map_decl(def);
        low.maps.insert(name.to_string(), decl.clone());
        decl
    }

    pub(super) fn map_decl(&mut self, def: &ast::MapDef) -> Option<ir::MapDecl> {
        let env = Env::new();
        let len = Kind::Quantity(Dim::Length);
        let mut ok = true;
        let mut origin = [0.0, 0.0];
        if let Some(o) = &def.origin {
            match self.value(o, Kind::Point, &env) {
                Some(Val::Pose(p)) => origin = [p.x, p.y],
                _ => ok = false,
            }
        }
        let (size, resolution, file) = match &def.source {
            ast::MapSource::Size { x, y, resolution } => {
                let xs = self.value(x, len, &env);
                let ys = self.value(y, len, &env);
                let rs = self.value(resolution, len, &env);
                let (Some(xs), Some(ys), Some(rs)) = (xs, ys, rs) else { return None };
                let pos = |x: f64| x > 0.0 && x <= 1000.0;
                ok &= self.range(&xs, x.span(), pos, "a map side must be more than 0 m and at most 1000 m");
                ok &= self.range(&ys, y.span(), pos, "a map side must be more than 0 m and at most 1000 m");
                ok &= self.range(&rs, resolution.span(), |r| r >= 0.001, "the resolution must be at least 1 mm");
                let (xs, ys, rs) = (xs.num()?, ys.num()?, rs.num()?);
                if ok && ((xs / rs).ceil() * (ys / rs).ceil() > 1e8) {
                    self.diags.push(
                        Diagnostic::error(
                            "E0204",
                            "the map has more than 100 million cells",
                            resolution.span(),
                            "too fine",
                        )
                        .with_help("use a coarser resolution (the paper's maps are 5 m × 5 m at 1 cm)"),
                    );
                    ok = false;
                }
                ([xs, ys], rs, None)
            }
            ast::MapSource::File { yaml, heights, max_height, span } => {
                let Value::Str { text: yaml_rel, span: yspan } = yaml else { return None };
                let max_h = match max_height {
                    Some(v) => {
                        let x = self.value(v, len, &env)?;
                        ok &= self.range(
                            &x,
                            v.span(),
                            |h| h > 0.0 && h <= 10.0,
                            "the height must be more than 0 m and at most 10 m",
                        );
                        x.num()?
                    }
                    None => 1.0,
                };
                let file_name = self.db.file(def.name.span.file).name.clone();
                let yaml_path = sibling(&file_name, yaml_rel);
                let info = self.read_map_yaml(&yaml_path, *yspan)?;
                if origin == [0.0, 0.0] && def.origin.is_none() {
                    origin = info.origin;
                }
                let heights_path = match heights {
                    Some(Value::Str { text, span: hspan }) => {
                        let p = sibling(&file_name, text);
                        match self.fs.read_bytes(&p).map_err(|e| e.to_string()).and_then(|b| pgm_size(&b)) {
                            Ok(dims) if dims == info.pixels => {}
                            Ok(dims) => {
                                self.diags.push(Diagnostic::error(
                                    "E0112",
                                    format!(
                                        "the height layer is {}×{} pixels but the map is {}×{}",
                                        dims.0, dims.1, info.pixels.0, info.pixels.1
                                    ),
                                    *hspan,
                                    "size differs from the map",
                                ));
                                ok = false;
                            }
                            Err(e) => {
                                self.diags.push(Diagnostic::error(
                                    "E0112",
                                    format!("cannot read the height layer `{}`: {e}", display_path(&p)),
                                    *hspan,
                                    "height layer",
                                ));
                                ok = false;
                            }
                        }
                        Some(absolute(&p))
                    }
                    _ => None,
                };
                let size = [info.pixels.0 as f64 * info.resolution, info.pixels.1 as f64 * info.resolution];
                let file =
                    ir::MapFile { yaml: absolute(&yaml_path), heights: heights_path, max_height: max_h, span: *span };
                (size, info.resolution, Some(file))
            }
        };
        let mut features = Vec::new();
        for f in &def.features {
            match self.feature(f, origin, size) {
                Some(x) => features.push(x),
                None => ok = false,
            }
        }
        if !ok {
            return None;
        }
        Some(ir::MapDecl { name: def.name.name.clone(), size, resolution, origin, features, file, span: def.name.span })
    }

    pub(super) fn read_map_yaml(&mut self, path: &Path, span: Span) -> Option<MapInfo> {
        let shown = display_path(path);
        let text = match self.fs.read(path) {
            Ok(t) => t,
            Err(e) => {
                self.diags.push(
                    Diagnostic::error("E0110", format!("cannot read `{shown}`: {e}"), span, "map file")
                        .with_help("the path is relative to the file that names it"),
                );
                return None;
            }
        };
        let info = parse_map_yaml(&text).and_then(|(image, resolution, origin)| {
            let img = path.parent().unwrap_or(Path::new("")).join(&image);
            let bytes =
                self.fs.read_bytes(&img).map_err(|e| format!("cannot read image `{}`: {e}", display_path(&img)))?;
            let pixels = pgm_size(&bytes).map_err(|e| format!("image `{}`: {e}", display_path(&img)))?;
            Ok(MapInfo { resolution, origin, pixels })
        });
        match info {
            Ok(i) => Some(i),
            Err(e) => {
                self.diags.push(
                    Diagnostic::error(
                        "E0112",
                        format!("`{shown}` is not a usable map_server map: {e}"),
                        span,
                        "map file",
                    )
                    .with_help(
                        "a map_server YAML names `image`, `resolution` and `origin: [x, y, yaw]`; the image is a PGM",
                    ),
                );
                None
            }
        }
    }

    pub(super) fn feature(&mut self, f: &ast::FeatureDef, origin: [f64; 2], size: [f64; 2]) -> Option<ir::Feature> {
        let env = Env::new();
        let kind = f.kind.name.as_str();
        let props: &[(&str, Kind, bool)] = match kind {
            "box" | "strip" | "platform" => &[
                ("at", Kind::Point, true),
                ("size", Kind::Point, true),
                ("height", Kind::Quantity(Dim::Length), true),
                ("yaw", Kind::Quantity(Dim::Angle), false),
            ],
            "stairs" => &[
                ("at", Kind::Point, true),
                ("facing", Kind::Quantity(Dim::Angle), true),
                ("steps", Kind::Count, true),
                ("rise", Kind::Quantity(Dim::Length), true),
                ("tread", Kind::Quantity(Dim::Length), true),
                ("width", Kind::Quantity(Dim::Length), false),
            ],
            "polygon" => &[("height", Kind::Quantity(Dim::Length), true)],
            _ => {
                let mut d =
                    Diagnostic::error("E0101", format!("unknown map feature `{kind}`"), f.kind.span, "not a feature");
                d = match suggest::closest(kind, FEATURES.iter().copied()) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help(format!("map features are {}", quote_list(FEATURES))),
                };
                self.diags.push(d);
                return None;
            }
        };
        let mut vals: BTreeMap<&str, (Val, Span)> = BTreeMap::new();
        let mut seen: BTreeMap<&str, Span> = BTreeMap::new();
        let mut ok = true;
        for p in &f.props {
            let Some((key, pk, _)) = props.iter().find(|(n, _, _)| *n == p.key.name) else {
                let names: Vec<&str> = props.iter().map(|(n, _, _)| *n).collect();
                let mut d = Diagnostic::error(
                    "E0102",
                    format!("a {kind} has no property `{}`", p.key.name),
                    p.key.span,
                    "unknown property",
                );
                d = d.with_help(format!("a {kind} takes {}", quote_list(&names)));
                self.diags.push(d);
                ok = false;
                continue;
            };
            if let Some(prev) = seen.get(key) {
                self.duplicate("property", &p.key, *prev);
                ok = false;
                continue;
            }
            seen.insert(key, p.key.span);
            match self.value(&p.value, *pk, &env) {
                Some(v) => {
                    vals.insert(key, (v, p.value.span()));
                }
                None => ok = false,
            }
        }
        let mut points = Vec::new();
        if kind == "polygon" {
            for v in &f.points {
                match self.value(v, Kind::Point, &env) {
                    Some(Val::Pose(p)) => points.push(([p.x, p.y], v.span())),
                    _ => ok = false,
                }
            }
        } else if let Some(v) = f.points.first() {
            self.diags.push(
                Diagnostic::error(
                    "E0102",
                    format!("a {kind} takes named properties only"),
                    v.span(),
                    "value without a property name",
                )
                .with_help(format!("write `{kind} at (x, y) …`")),
            );
            ok = false;
        }
        if !ok {
            return None;
        }
        let missing: Vec<&str> =
            props.iter().filter(|(n, _, req)| *req && !vals.contains_key(n)).map(|(n, _, _)| *n).collect();
        if !missing.is_empty() {
            self.diags.push(
                Diagnostic::error(
                    "E0107",
                    format!("this {kind} needs {}", quote_list(&missing)),
                    f.kind.span,
                    "incomplete feature",
                )
                .with_help(format!(
                    "add {}",
                    missing.iter().map(|m| format!("`{m} …`")).collect::<Vec<_>>().join(", ")
                )),
            );
            return None;
        }
        let num = |k: &str| vals.get(k).and_then(|(v, _)| v.num()).unwrap_or(0.0);
        let pt = |k: &str| match vals.get(k) {
            Some((Val::Pose(p), s)) => ([p.x, p.y], *s),
            _ => ([0.0, 0.0], f.span),
        };
        let inside = |p: [f64; 2]| {
            p[0] >= origin[0] - 1e-9
                && p[1] >= origin[1] - 1e-9
                && p[0] <= origin[0] + size[0] + 1e-9
                && p[1] <= origin[1] + size[1] + 1e-9
        };
        let outside = |this: &mut Self, p: [f64; 2], s: Span| {
            if !inside(p) {
                this.diags.push(
                    Diagnostic::error(
                        "E0208",
                        format!("({} m, {} m) is outside the map", fmt_num(p[0]), fmt_num(p[1])),
                        s,
                        "outside the map",
                    )
                    .with_help(format!(
                        "the map covers x {} m … {} m and y {} m … {} m",
                        fmt_num(origin[0]),
                        fmt_num(origin[0] + size[0]),
                        fmt_num(origin[1]),
                        fmt_num(origin[1] + size[1])
                    )),
                );
                false
            } else {
                true
            }
        };
        let height_ok = |this: &mut Self| -> bool {
            match vals.get("height") {
                Some((v, s)) => {
                    this.range(v, *s, |h| h > 0.0 && h <= 10.0, "a height must be more than 0 m and at most 10 m")
                }
                None => true,
            }
        };
        let kind_ir = match kind {
            "stairs" => {
                let (at, at_span) = pt("at");
                let mut good = outside(self, at, at_span);
                for k in ["rise", "tread", "width"] {
                    if let Some((v, s)) = vals.get(k) {
                        good &= self.range(v, *s, |x| x > 0.0 && x <= 10.0, &format!("the {k} must be more than 0 m"));
                    }
                }
                let steps = match vals.get("steps") {
                    Some((Val::Count(n), s)) => {
                        if *n == 0 || *n > 1000 {
                            self.diags.push(Diagnostic::error(
                                "E0204",
                                "a flight has 1 to 1000 steps",
                                *s,
                                "out of range",
                            ));
                            good = false;
                        }
                        *n
                    }
                    _ => 1,
                };
                if !good {
                    return None;
                }
                let width = vals.get("width").and_then(|(v, _)| v.num()).unwrap_or(0.6);
                ir::FeatureKind::Stairs {
                    at,
                    facing: num("facing"),
                    steps,
                    rise: num("rise"),
                    tread: num("tread"),
                    width,
                }
            }
            "polygon" => {
                if !height_ok(self) {
                    return None;
                }
                if points.len() < 3 {
                    self.diags.push(
                        Diagnostic::error(
                            "E0107",
                            format!("a polygon needs at least 3 points, found {}", points.len()),
                            f.kind.span,
                            "too few points",
                        )
                        .with_help("write `polygon (x1, y1) (x2, y2) (x3, y3) height …`"),
                    );
                    return None;
                }
                let mut good = true;
                for (p, s) in &points {
                    good &= outside(self, *p, *s);
                }
                if !good {
                    return None;
                }
                let mut pts: Vec<[f64; 2]> = points.iter().map(|(p, _)| *p).collect();
                let area2: f64 = (0..pts.len())
                    .map(|i| {
                        let (a, b) = (pts[i], pts[(i + 1) % pts.len()]);
                        a[0] * b[1] - b[0] * a[1]
                    })
                    .sum();
                if area2.abs() < 1e-12 {
                    self.diags.push(Diagnostic::error(
                        "E0204",
                        "the polygon has no area",
                        f.span,
                        "degenerate polygon",
                    ));
                    return None;
                }
                if area2 < 0.0 {
                    pts.reverse();
                }
                ir::FeatureKind::Polygon { points: pts, height: num("height") }
            }
            _ => {
                let (at, at_span) = pt("at");
                let (sz, sz_span) = pt("size");
                let mut good = outside(self, at, at_span) & height_ok(self);
                if sz[0] <= 0.0 || sz[1] <= 0.0 {
                    self.diags.push(Diagnostic::error(
                        "E0204",
                        "a size must be more than 0 m on both sides",
                        sz_span,
                        "out of range",
                    ));
                    good = false;
                }
                if !good {
                    return None;
                }
                let yaw = num("yaw");
                let height = num("height");
                match kind {
                    "box" => ir::FeatureKind::Box { center: at, size: sz, yaw, height },
                    "strip" => ir::FeatureKind::Strip { center: at, size: sz, yaw, height },
                    _ => ir::FeatureKind::Platform { center: at, size: sz, yaw, height },
                }
            }
        };
        Some(ir::Feature { kind: kind_ir, span: f.span })
    }

    pub(super) fn inside_map(&mut self, decl: &ir::MapDecl, p: Pose2, span: Span, what: &str) -> bool {
        let [ox, oy] = decl.origin;
        let [sx, sy] = decl.size;
        let eps = 1e-9;
        if p.x >= ox - eps && p.y >= oy - eps && p.x <= ox + sx + eps && p.y <= oy + sy + eps {
            return true;
        }
        self.diags.push(
            Diagnostic::error(
                "E0208",
                format!("{what} ({} m, {} m) is outside map `{}`", fmt_num(p.x), fmt_num(p.y), decl.name),
                span,
                "outside the map",
            )
            .with_related(decl.span, "map declared here")
            .with_help(format!(
                "the map covers x {} m … {} m and y {} m … {} m",
                fmt_num(ox),
                fmt_num(ox + sx),
                fmt_num(oy),
                fmt_num(oy + sy)
            )),
        );
        false
    }
}

pub(super) struct MapInfo {
    pub(super) resolution: f64,
    pub(super) origin: [f64; 2],
    pub(super) pixels: (u32, u32),
}

/// The keys of a map_server YAML the language needs: `image`, `resolution`, `origin`.
pub(super) fn parse_map_yaml(text: &str) -> Result<(String, f64, [f64; 2]), String> {
    let (mut image, mut res, mut origin) = (None, None, None);
    for line in text.lines() {
        let line = line.split('#').next().unwrap_or("");
        let Some((k, v)) = line.split_once(':') else { continue };
        let v = v.trim();
        match k.trim() {
            "image" => image = Some(v.trim_matches(|c| c == '"' || c == '\'').to_string()),
            "resolution" => res = Some(v.parse::<f64>().map_err(|_| format!("resolution `{v}` is not a number"))?),
            "origin" => {
                let inner = v.trim_start_matches('[').trim_end_matches(']');
                let nums: Result<Vec<f64>, _> = inner.split(',').map(|x| x.trim().parse::<f64>()).collect();
                match nums {
                    Ok(n) if n.len() == 3 && n.iter().all(|x| x.is_finite()) => origin = Some([n[0], n[1]]),
                    _ => return Err(format!("origin `{v}` is not `[x, y, yaw]`")),
                }
            }
            _ => {}
        }
    }
    let image = image.ok_or("no `image`")?;
    let res = res.ok_or("no `resolution`")?;
    if !(res.is_finite() && res > 0.0) {
        return Err(format!("resolution {res} must be more than 0"));
    }
    Ok((image, res, origin.ok_or("no `origin`")?))
}

/// Width and height from a PGM (P5 binary or P2 text) header.
pub(super) fn pgm_size(bytes: &[u8]) -> Result<(u32, u32), String> {
    let mut fields = Vec::new();
    let mut i = 0;
    while fields.len() < 4 && i < bytes.len() {
        match bytes[i] {
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            c if c.is_ascii_whitespace() => i += 1,
            _ => {
                let start = i;
                while i < bytes.len() && !bytes[i].is_ascii_whitespace() {
                    i += 1;
                }
                fields.push(String::from_utf8_lossy(&bytes[start..i]).to_string());
            }
        }
    }
    if fields.len() < 4 || !(fields[0] == "P5" || fields[0] == "P2") {
        return Err("not a PGM image (P5 or P2)".to_string());
    }
    let w: u32 = fields[1].parse().map_err(|_| "bad PGM width".to_string())?;
    let h: u32 = fields[2].parse().map_err(|_| "bad PGM height".to_string())?;
    if w == 0 || h == 0 || w > 100_000 || h > 100_000 {
        return Err(format!("PGM size {w}×{h} is out of range"));
    }
    Ok((w, h))
}
