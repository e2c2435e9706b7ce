//! Gaits: presets merged along `extends`, parameter overrides, derived parameters and the
//! checked [`ir::Gait`] in effect.

use super::*;

impl<'a> Checker<'a> {
    pub(super) fn preset(&mut self, low: &mut Lowering<'_>, name: &str, chain: &mut Vec<String>) -> Option<Preset> {
        if let Some(p) = low.presets.get(name) {
            return p.clone();
        }
        let def = *low.defs.gaits.get(name)?;
        if chain.iter().any(|c| c == name) {
            self.diags.push(
                Diagnostic::error("E0111", format!("gait `{name}` extends itself"), def.name.span, "part of a cycle")
                    .with_help("a gait may extend another gait, but not one that extends it back"),
            );
            low.presets.insert(name.to_string(), None);
            return None;
        }
        chain.push(name.to_string());
        let mut values = BTreeMap::new();
        let mut ok = true;
        if let Some(base) = &def.extends {
            match self.preset(low, &base.name, chain) {
                Some(p) => values = p.values,
                None => {
                    ok = false;
                    if !low.defs.gaits.contains_key(&base.name) {
                        let mut d = Diagnostic::error(
                            "E0106",
                            format!("unknown gait `{}`", base.name),
                            base.span,
                            "not defined",
                        );
                        if let Some(s) = suggest::closest(&base.name, low.defs.gaits.keys().map(String::as_str)) {
                            d = d.with_help(format!("did you mean `{s}`?"));
                        }
                        self.diags.push(d);
                    }
                }
            }
        }
        chain.pop();
        let mut own: BTreeMap<&'static str, Span> = BTreeMap::new();
        for p in &def.params {
            let Some((key, kind)) = self.gait_param(&p.name) else {
                ok = false;
                continue;
            };
            if let Some(prev) = own.get(key) {
                self.duplicate("gait parameter", &p.name, *prev);
                continue;
            }
            own.insert(key, p.name.span);
            match self.value(&p.value, kind, &Env::new()) {
                Some(v) => {
                    values.insert(key, (v, p.value.span()));
                }
                None => ok = false,
            }
        }
        let mut preset = Preset { name: name.to_string(), span: def.name.span, values };
        apply_derived(&mut preset.values);
        if ok && def.extends.is_none() {
            let missing: Vec<&str> = GAIT_PARAMS
                .iter()
                .map(|(n, _)| *n)
                .filter(|n| !DERIVED_PARAMS.contains(n) && !preset.values.contains_key(n))
                .collect();
            if !missing.is_empty() {
                self.diags.push(
                    Diagnostic::error(
                        "E0107",
                        format!("gait `{name}` does not set {}", quote_list(&missing)),
                        def.name.span,
                        "incomplete gait",
                    )
                    .with_help(
                        "a gait without `extends` must set every parameter; or write `gait NAME extends natural { … }`",
                    ),
                );
                ok = false;
            }
        }
        if ok {
            ok = self.build_gait(&preset, &[]).is_some();
        }
        let result = if ok { Some(preset) } else { None };
        low.presets.insert(name.to_string(), result.clone());
        result
    }

    pub(super) fn gait_param(&mut self, name: &ast::Ident) -> Option<(&'static str, Kind)> {
        if let Some((n, k)) = GAIT_PARAMS.iter().find(|(n, _)| *n == name.name) {
            return Some((n, *k));
        }
        let mut d = Diagnostic::error(
            "E0102",
            format!("unknown gait parameter `{}`", name.name),
            name.span,
            "unknown parameter",
        );
        d = match suggest::closest(&name.name, GAIT_PARAMS.iter().map(|(n, _)| *n)) {
            Some(s) => d.with_help(format!("did you mean `{s}`?")),
            None => d.with_help(format!(
                "gait parameters are {}",
                quote_list(&GAIT_PARAMS.iter().map(|(n, _)| *n).collect::<Vec<_>>())
            )),
        };
        self.diags.push(d);
        None
    }

    /// The gait of a preset with overrides, range-checked. `None` (with diagnostics) if invalid.
    pub(super) fn build_gait(&mut self, preset: &Preset, overrides: &[(&'static str, Val, Span)]) -> Option<Gait> {
        let mut values = preset.values.clone();
        let mut last_span = preset.span;
        for (k, v, s) in overrides {
            values.insert(k, (v.clone(), *s));
            last_span = *s;
        }
        if overrides.iter().any(|(k, _, _)| DERIVED_PARAMS.contains(k)) {
            apply_derived(&mut values);
        }
        if values.values().any(|(v, _)| *v == Val::Sym) {
            return None;
        }
        let num = |k: &str| values.get(k).and_then(|(v, _)| v.num()).unwrap_or(f64::NAN);
        let span_of = |k: &str| values.get(k).map_or(preset.span, |(_, s)| *s);
        let mut ok = true;
        let checks: [GaitCheck; 7] = [
            ("step_length", |x| x > 0.0 && x <= 1.0, "the step length must be more than 0 m and at most 1 m"),
            ("step_width", |x| x > 0.0 && x <= 1.0, "the step width must be more than 0 m and at most 1 m"),
            ("cycle", |x| x > 0.0 && x <= 60.0, "the cycle must be more than 0 s and at most 60 s"),
            ("foot_lift", |x| (0.0..=0.5).contains(&x), "the foot lift must be between 0 m and 0.5 m"),
            ("zmp_margin", |x| (0.0..=0.2).contains(&x), "the ZMP margin must be between 0 m and 0.2 m"),
            (
                "max_turn_per_step",
                |x| x > 0.0 && x <= PI / 2.0,
                "the turn per step must be more than 0 deg and at most 90 deg",
            ),
            ("cycle", |x| x.is_finite(), "the cycle must be finite"),
        ];
        for (k, f, what) in checks {
            let v = Val::Num(num(k));
            ok &= self.range(&v, span_of(k), f, what);
        }
        let cycle = num("cycle");
        let support = |k: &str, this: &mut Self| -> Option<f64> {
            let (v, s) = values.get(k)?;
            match v {
                Val::Frac(f) => {
                    if this.range_lazy(
                        v,
                        *s,
                        |x| x > 0.0 && x < 1.0,
                        || format!("{} must be more than 0 % and less than 100 % of the cycle", k.replace('_', " ")),
                    ) {
                        Some(f * cycle)
                    } else {
                        None
                    }
                }
                Val::Num(t) => {
                    if this.range_lazy(
                        v,
                        *s,
                        |x| x > 0.0,
                        || format!("{} must be longer than 0 s", k.replace('_', " ")),
                    ) {
                        Some(*t)
                    } else {
                        None
                    }
                }
                _ => None,
            }
        };
        let single = support("single_support", self);
        let double = support("double_support", self);
        let (Some(single), Some(double)) = (single, double) else { return None };
        if !ok {
            return None;
        }
        if (single + double - cycle).abs() > 1e-6 {
            let (ss, ds, cs) = (span_of("single_support"), span_of("double_support"), span_of("cycle"));
            // Label the most recently written of the three as the primary.
            let mut spans = [(ss, "single support"), (ds, "double support"), (cs, "cycle")];
            // The most recent override is the primary; else the last written in the preset.
            let rank = |s: Span| overrides.iter().rposition(|(_, _, o)| *o == s).map_or(0, |i| i + 1);
            spans.sort_by_key(|(s, _)| (rank(*s), s.file, s.start));
            let (primary, pname) = spans[2];
            let mut d = Diagnostic::error(
                "E0205",
                format!(
                    "single support {} s + double support {} s is {} s, but the cycle is {} s",
                    fmt_num(single),
                    fmt_num(double),
                    fmt_num(single + double),
                    fmt_num(cycle)
                ),
                primary,
                format!("{pname} set here"),
            );
            for (s, n) in &spans[..2] {
                d = d.with_related(*s, format!("{n} set here"));
            }
            let fix = (cycle - single).max(0.0);
            self.diags.push(d.with_help(format!(
                "one cycle is one single plus one double support; with this cycle and single support, double support would be {} s",
                fmt_num(fix)
            )));
            return None;
        }
        let word = |k: &str| match values.get(k) {
            Some((Val::Word(w), _)) => w.clone(),
            _ => String::new(),
        };
        let sole_mode = if word("sole") == "level" { ir::SoleMode::Level } else { ir::SoleMode::HeelToe };
        let arm_swing = matches!(values.get("arm_swing"), Some((Val::Switch(true), _)));
        Some(Gait {
            preset: preset.name.clone(),
            step_length: num("step_length"),
            step_width: num("step_width"),
            cycle,
            single_support: single,
            double_support: double,
            foot_lift: num("foot_lift"),
            sole_mode,
            zmp_margin: num("zmp_margin"),
            max_turn_per_step: num("max_turn_per_step"),
            arm_swing,
            span: last_span,
        })
    }

    /// Parse a parameter list (`set`, `with`) into overrides.
    pub(super) fn overrides(&mut self, params: &[ast::Param], env: &Env) -> Vec<(&'static str, Val, Span)> {
        let mut out: Vec<(&'static str, Val, Span)> = Vec::new();
        let mut seen: BTreeMap<&'static str, Span> = BTreeMap::new();
        for p in params {
            let Some((key, kind)) = self.gait_param(&p.name) else { continue };
            if let Some(prev) = seen.get(key) {
                self.duplicate("gait parameter", &p.name, *prev);
                continue;
            }
            seen.insert(key, p.name.span);
            if let Some(v) = self.value(&p.value, kind, env) {
                out.push((key, v, p.value.span()));
            }
        }
        out
    }

    pub(super) fn set_gait(&mut self, state: &mut GaitState) {
        state.current = match &state.preset {
            Some(p) => self.build_gait(p, &state.overrides),
            None => None,
        };
    }
}

/// `speed` and `turn_rate` set `step_length` and `max_turn_per_step` (one step per cycle).
pub(super) fn apply_derived(values: &mut BTreeMap<&'static str, (Val, Span)>) {
    let cycle = values.get("cycle").and_then(|(v, _)| v.num());
    if let (Some((Val::Num(v), s)), Some(c)) = (values.get("speed").cloned(), cycle) {
        values.insert("step_length", (Val::Num(v * c), s));
    }
    if let (Some((Val::Num(v), s)), Some(c)) = (values.get("turn_rate").cloned(), cycle) {
        values.insert("max_turn_per_step", (Val::Num(v * c), s));
    }
    values.remove("speed");
    values.remove("turn_rate");
}
