//! Values: evaluating literals, names and quantities against the kind a position expects, with
//! units converted to SI, and the range checks on them.

use super::*;

impl<'a> Checker<'a> {
    // The error path carries a whole diagnostic; it is not hot, so it is not boxed.
    #[allow(clippy::result_large_err)]
    pub(super) fn eval(&self, v: &Value, want: Kind, env: &Env) -> Result<Val, Diagnostic> {
        match v {
            Value::Name(id) => {
                if let Some(b) = env.get(&id.name) {
                    // A parameter of an unknown type (already reported) fits anywhere.
                    if b.kind == Kind::Word(&[]) {
                        return Ok(Val::Sym);
                    }
                    let ok = b.kind == want
                        || (want == Kind::TimeOrPercent
                            && matches!(b.kind, Kind::Quantity(Dim::Time) | Kind::Quantity(Dim::Percent)))
                        || (want == Kind::Point && b.kind == Kind::Pose);
                    if !ok {
                        return Err(Diagnostic::error(
                            "E0202",
                            format!("expected {}, found the {} parameter `{}`", want.describe(), b.type_name, id.name),
                            id.span,
                            format!("this is a `{}`", b.type_name),
                        )
                        .with_related(b.decl, "parameter declared here"));
                    }
                    return Ok(b.value.clone());
                }
                if let Kind::Word(words) = want {
                    if words.contains(&id.name.as_str()) {
                        return Ok(Val::Word(id.name.clone()));
                    }
                    let mut d = Diagnostic::error(
                        "E0207",
                        format!("`{}` is not {}", id.name, want.describe()),
                        id.span,
                        "not a valid choice",
                    );
                    if let Some(s) = suggest::closest(&id.name, words.iter().copied()) {
                        d = d.with_help(format!("did you mean `{s}`?"));
                    }
                    return Err(d);
                }
                let mut d = Diagnostic::error("E0106", format!("unknown name `{}`", id.name), id.span, "not defined");
                d = match suggest::closest(&id.name, env.keys().map(String::as_str)) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help(format!("expected {} here", want.describe())),
                };
                Err(d)
            }
            Value::Quantity { number, text, unit, span } => {
                self.eval_quantity(*number, text, unit.as_ref(), *span, want)
            }
            Value::Pose { x, y, facing, span } => {
                if !matches!(want, Kind::Pose | Kind::Point) {
                    return Err(mismatch(want, "a pose", *span));
                }
                let xv = self.eval(x, Kind::Quantity(Dim::Length), env)?;
                let yv = self.eval(y, Kind::Quantity(Dim::Length), env)?;
                let yaw = match facing {
                    Some(f) if want == Kind::Point => {
                        return Err(Diagnostic::error("E0202", "a point has no facing", f.span(), "remove this")
                            .with_help("write just `(x, y)` here"));
                    }
                    Some(f) => self.eval(f, Kind::Quantity(Dim::Angle), env)?,
                    None => Val::Num(0.0),
                };
                match (xv, yv, yaw) {
                    (Val::Num(x), Val::Num(y), Val::Num(yaw)) => Ok(Val::Pose(Pose2 { x, y, yaw })),
                    _ => Ok(Val::Sym),
                }
            }
            Value::Str { span, .. } => Err(mismatch(want, "a string", *span)),
            Value::Switch { on, span } => {
                if want == Kind::Switch {
                    Ok(Val::Switch(*on))
                } else {
                    Err(mismatch(want, "a switch", *span))
                }
            }
        }
    }

    #[allow(clippy::result_large_err)]
    pub(super) fn eval_quantity(
        &self,
        number: f64,
        text: &str,
        unit: Option<&ast::Ident>,
        span: Span,
        want: Kind,
    ) -> Result<Val, Diagnostic> {
        if !number.is_finite() {
            return Err(Diagnostic::error("E0204", format!("the number `{text}` is too large"), span, "out of range"));
        }
        let dims: &[Dim] = match want {
            Kind::Quantity(d) => one_dim(d),
            Kind::TimeOrPercent => &[Dim::Time, Dim::Percent],
            Kind::Count => {
                if let Some(u) = unit {
                    return Err(Diagnostic::error(
                        "E0206",
                        format!("a count has no unit, found `{}`", u.name),
                        u.span,
                        "remove the unit",
                    )
                    .with_help(format!("write `{text}`")));
                }
                if number < 0.0 || number.fract() != 0.0 || number > u32::MAX as f64 {
                    return Err(Diagnostic::error(
                        "E0206",
                        format!("`{text}` is not a whole count"),
                        span,
                        "expected 0, 1, 2, …",
                    ));
                }
                return Ok(Val::Count(number as u32));
            }
            Kind::Word(_) | Kind::Switch | Kind::Pose | Kind::Point => {
                return Err(mismatch(want, "a number", span));
            }
        };
        let Some(u) = unit else {
            let d = dims[0];
            return Err(Diagnostic::error(
                "E0201",
                format!("this number needs a unit: expected {}", want.describe()),
                span,
                "bare number",
            )
            .with_help(format!("did you mean `{text} {}`?", d.default_unit())));
        };
        let Some((dim, factor)) = units::lookup(&u.name) else {
            let mut d = Diagnostic::error("E0203", format!("unknown unit `{}`", u.name), u.span, "unknown unit");
            d = match units::suggest(&u.name) {
                Some(s) => d.with_help(format!("did you mean `{text} {s}`?")),
                None => d.with_help("units are m, cm, mm, deg, rad, s, ms, %, m/s, cm/s, deg/s and rad/s"),
            };
            return Err(d);
        };
        if !dims.contains(&dim) {
            return Err(Diagnostic::error(
                "E0202",
                format!("expected {}, found {} `{text} {}`", want.describe(), dim.article_name(), u.name),
                span,
                format!("this is {}", dim.article_name()),
            )
            .with_help(format!("write {} such as `{text} {}`", want.describe(), dims[0].default_unit())));
        }
        let si = number * factor;
        Ok(if dim == Dim::Percent { Val::Frac(si) } else { Val::Num(si) })
    }

    /// Evaluate, report on error, and return `None` when it failed.
    pub(super) fn value(&mut self, v: &Value, want: Kind, env: &Env) -> Option<Val> {
        match self.eval(v, want, env) {
            Ok(x) => Some(x),
            Err(d) => {
                self.diags.push(d);
                None
            }
        }
    }

    /// Range check (skipped for symbolic values): `ok(x)` must hold.
    pub(super) fn range(&mut self, val: &Val, span: Span, ok: impl Fn(f64) -> bool, what: &str) -> bool {
        self.range_lazy(val, span, ok, || what.to_string())
    }

    /// [`Self::range`] with the message built only when the value is out of range (hot paths).
    pub(super) fn range_lazy(
        &mut self,
        val: &Val,
        span: Span,
        ok: impl Fn(f64) -> bool,
        what: impl FnOnce() -> String,
    ) -> bool {
        let Some(x) = val.num() else { return true };
        if ok(x) {
            return true;
        }
        let what = what();
        let snippet = self.db.snippet(span).to_string();
        self.diags.push(Diagnostic::error("E0204", format!("{what}, found `{snippet}`"), span, "out of range"));
        false
    }
}

pub(super) fn mismatch(want: Kind, found: &str, span: Span) -> Diagnostic {
    Diagnostic::error("E0202", format!("expected {}, found {found}", want.describe()), span, format!("this is {found}"))
}

/// A one-element slice for a dimension (static, so no allocation per value).
pub(super) fn one_dim(d: Dim) -> &'static [Dim] {
    match d {
        Dim::Length => &[Dim::Length],
        Dim::Angle => &[Dim::Angle],
        Dim::Time => &[Dim::Time],
        Dim::Percent => &[Dim::Percent],
        Dim::Speed => &[Dim::Speed],
        Dim::TurnRate => &[Dim::TurnRate],
    }
}
