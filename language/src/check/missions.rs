//! Missions and routines: routine signatures, statement checking and lowering, routine calls
//! and `repeat` expansion into [`ir::Statement`]s.

use super::*;

impl<'a> Checker<'a> {
    pub(super) fn routine_signature(&mut self, low: &mut Lowering<'_>, name: &str) {
        let Some(def) = low.defs.routines.get(name).copied() else { return };
        let mut sig = Vec::new();
        let mut seen: BTreeMap<String, Span> = BTreeMap::new();
        for p in &def.params {
            if let Some(prev) = seen.get(&p.name.name) {
                self.duplicate("parameter", &p.name, *prev);
                continue;
            }
            seen.insert(p.name.name.clone(), p.name.span);
            let Some((_, kind)) = TYPES.iter().find(|(n, _)| *n == p.ty.name) else {
                let mut d =
                    Diagnostic::error("E0106", format!("unknown type `{}`", p.ty.name), p.ty.span, "not a type");
                d = match suggest::closest(&p.ty.name, TYPES.iter().map(|(n, _)| *n)) {
                    Some(s) => d.with_help(format!("did you mean `{s}`?")),
                    None => d.with_help(format!(
                        "types are {}",
                        quote_list(&TYPES.iter().map(|(n, _)| *n).collect::<Vec<_>>())
                    )),
                };
                self.diags.push(d);
                sig.push((p.name.name.clone(), Kind::Word(&[]), p.ty.name.clone(), p.span, Some(Val::Sym)));
                continue;
            };
            let default = p.default.as_ref().and_then(|v| self.value(v, *kind, &Env::new()));
            let default = if p.default.is_some() && default.is_none() { Some(Val::Sym) } else { default };
            sig.push((p.name.name.clone(), *kind, p.ty.name.clone(), p.span, default));
        }
        low.routine_kinds.insert(name.to_string(), sig);
    }

    pub(super) fn symbolic_env(&self, low: &Lowering<'_>, routine: &str) -> Env {
        let mut env = Env::new();
        for (n, k, t, s, _) in low.routine_kinds.get(routine).into_iter().flatten() {
            env.insert(n.clone(), Binding { kind: *k, type_name: t.clone(), decl: *s, value: Val::Sym });
        }
        env
    }

    pub(super) fn mission(
        &mut self,
        low: &mut Lowering<'_>,
        m: &ast::MissionDef,
        robot: (String, Span),
        default_gait: Option<&ast::Ident>,
    ) -> Option<ir::Mission> {
        let env = Env::new();
        let mut ok = true;
        let map = match &m.map {
            Some(n) => match self.map(low, &n.name) {
                Some(decl) => Some(decl),
                None => {
                    if !low.defs.maps.contains_key(&n.name) {
                        let mut d =
                            Diagnostic::error("E0106", format!("unknown map `{}`", n.name), n.span, "not defined");
                        d = match suggest::closest(&n.name, low.defs.maps.keys().map(String::as_str)) {
                            Some(s) => d.with_help(format!("did you mean `{s}`?")),
                            None => d.with_help(
                                "define it with `map NAME 5 m x 5 m resolution 1 cm { … }` or `use map NAME`",
                            ),
                        };
                        self.diags.push(d);
                    }
                    ok = false;
                    None
                }
            },
            None => None,
        };
        let start = match &m.start {
            Some(v) => match self.value(v, Kind::Pose, &env) {
                Some(Val::Pose(p)) => {
                    if let Some(decl) = &map {
                        ok &= self.inside_map(decl, p, v.span(), "the start");
                    }
                    p
                }
                _ => {
                    ok = false;
                    Pose2::default()
                }
            },
            None => Pose2::default(),
        };
        let gait_name = m.gait.as_ref().or(default_gait);
        let (preset_name, preset_span) = match gait_name {
            Some(g) => (g.name.clone(), g.span),
            None => ("natural".to_string(), m.name.span),
        };
        let preset = self.preset(low, &preset_name, &mut Vec::new());
        if preset.is_none() && !low.defs.gaits.contains_key(&preset_name) {
            if gait_name.is_none_or(|g| !self.module_missing(g.span)) && !self.gait_use_failed {
                let mut d =
                    Diagnostic::error("E0106", format!("unknown gait `{preset_name}`"), preset_span, "not defined");
                if let Some(s) = suggest::closest(&preset_name, low.defs.gaits.keys().map(String::as_str)) {
                    d = d.with_help(format!("did you mean `{s}`?"));
                }
                self.diags.push(d);
            }
            ok = false;
        }
        let mut state = GaitState { preset, overrides: Vec::new(), current: None };
        self.set_gait(&mut state);
        let initial = state.current.clone();
        let mut out = Vec::new();
        let mut ctx = Expand {
            out: Some(&mut out),
            trace: Vec::new(),
            calls: Vec::new(),
            has_map: Some(map.as_ref().map(|d| (d.clone(), m.name.span))),
            overflow: false,
        };
        self.block(low, &m.body, &env, &mut state, &mut ctx);
        let gait = initial?;
        if !ok {
            return None;
        }
        Some(ir::Mission {
            name: m.name.name.clone(),
            robot: robot.0,
            robot_span: robot.1,
            map,
            start,
            gait,
            statements: out,
            span: m.span,
        })
    }

    pub(super) fn block(
        &mut self,
        low: &mut Lowering<'_>,
        stmts: &[ast::Stmt],
        env: &Env,
        state: &mut GaitState,
        ctx: &mut Expand<'_>,
    ) {
        for s in stmts {
            if ctx.overflow {
                return;
            }
            self.stmt(low, s, env, state, ctx);
        }
    }

    pub(super) fn needs_map(&mut self, ctx: &Expand<'_>, s: &ast::Stmt, what: &str) -> Option<Option<ir::MapDecl>> {
        match &ctx.has_map {
            Some(Some((decl, _))) => Some(Some(decl.clone())),
            Some(None) => {
                self.diags.push(
                    Diagnostic::error(
                        "E0114",
                        format!("`{what}` needs a map, but the mission has none"),
                        s.span,
                        "needs a map",
                    )
                    .with_help("give the mission a map: `mission NAME on MAP start (…) { … }`"),
                );
                None
            }
            // Routine bodies checked on their own: the caller's mission decides.
            None => Some(None),
        }
    }

    pub(super) fn stmt(
        &mut self,
        low: &mut Lowering<'_>,
        s: &ast::Stmt,
        env: &Env,
        state: &mut GaitState,
        ctx: &mut Expand<'_>,
    ) {
        let len = Kind::Quantity(Dim::Length);
        let ang = Kind::Quantity(Dim::Angle);
        let time = Kind::Quantity(Dim::Time);
        let motion = match &s.kind {
            StmtKind::Stand { duration } => {
                let Some(d) = self.value(duration, time, env) else { return };
                if !self.range(&d, duration.span(), |t| (0.0..=3600.0).contains(&t), "a stand lasts 0 s to 1 hour") {
                    return;
                }
                ir::Motion::Stand { duration: d.num().unwrap_or(0.0) }
            }
            StmtKind::Walk { distance, dir } => {
                let Some(d) = self.value(distance, len, env) else { return };
                if !self.range(
                    &d,
                    distance.span(),
                    |x| x > 0.0 && x <= 1000.0,
                    "a walk distance must be more than 0 m and at most 1000 m",
                ) {
                    if d.num().is_some_and(|x| x < 0.0)
                        && let Some(last) = self.diags.last_mut()
                    {
                        last.help = Some("to walk backwards write `walk 1 m backward`".to_string());
                    }
                    return;
                }
                let direction = match dir {
                    None | Some((WalkDir::Forward, _)) => 0.0,
                    Some((WalkDir::Backward, _)) => PI,
                    Some((WalkDir::Left, _)) => PI / 2.0,
                    Some((WalkDir::Right, _)) => -PI / 2.0,
                    Some((WalkDir::Angle(v), _)) => match self.value(v, ang, env) {
                        Some(a) => a.num().unwrap_or(0.0),
                        None => return,
                    },
                };
                ir::Motion::Walk { distance: d.num().unwrap_or(0.0), direction }
            }
            StmtKind::Turn { side, angle } => {
                let Some(a) = self.value(angle, ang, env) else { return };
                let limit = 4.0 * PI + 1e-9;
                let angle_rad = match side {
                    Some((side, _)) => {
                        if !self.range(
                            &a,
                            angle.span(),
                            |x| x > 0.0 && x <= limit,
                            "with `left` or `right`, the angle must be more than 0 deg and at most 720 deg",
                        ) {
                            return;
                        }
                        let x = a.num().unwrap_or(0.0);
                        if *side == Side::Left { x } else { -x }
                    }
                    None => {
                        if !self.range(
                            &a,
                            angle.span(),
                            |x| x != 0.0 && x.abs() <= limit,
                            "a turn must be non-zero and at most 720 deg",
                        ) {
                            return;
                        }
                        a.num().unwrap_or(0.0)
                    }
                };
                ir::Motion::Turn { angle: angle_rad }
            }
            StmtKind::Sidestep { side, distance } => {
                let Some(d) = self.value(distance, len, env) else { return };
                if !self.range(
                    &d,
                    distance.span(),
                    |x| x > 0.0 && x <= 100.0,
                    "a sidestep must be more than 0 m and at most 100 m",
                ) {
                    return;
                }
                let x = d.num().unwrap_or(0.0);
                ir::Motion::Sidestep { distance: if side.0 == Side::Left { x } else { -x } }
            }
            StmtKind::Stairs { up, count } => {
                let Some(n) = self.value(count, Kind::Count, env) else { return };
                if let Val::Count(c) = n
                    && !(1..=1000).contains(&c)
                {
                    self.diags.push(Diagnostic::error("E0204", "climb 1 to 1000 stairs", count.span(), "out of range"));
                    return;
                }
                if self.needs_map(ctx, s, "climb stairs").is_none() {
                    return;
                }
                ir::Motion::Stairs { up: *up, steps: if let Val::Count(c) = n { c } else { 1 } }
            }
            StmtKind::Platform { up } => {
                if self.needs_map(ctx, s, if *up { "step onto platform" } else { "step off platform" }).is_none() {
                    return;
                }
                ir::Motion::Platform { up: *up }
            }
            StmtKind::Kick { foot, strength, toward } => {
                let st = match strength {
                    Some(v) => {
                        let Some(x) = self.value(v, Kind::Quantity(Dim::Percent), env) else { return };
                        if !self.range(
                            &x,
                            v.span(),
                            |f| f > 0.0 && f <= 1.0,
                            "a kick's strength is more than 0 % and at most 100 %",
                        ) {
                            return;
                        }
                        x.num().unwrap_or(1.0)
                    }
                    None => 1.0,
                };
                let Some(dir) = self.value(toward, ang, env) else { return };
                let foot = if foot.0 == Side::Left { ir::Foot::Left } else { ir::Foot::Right };
                ir::Motion::Kick { foot, strength: st, direction: dir.num().unwrap_or(0.0) }
            }
            StmtKind::Navigate { goal, opts } => {
                let Some(g) = self.value(goal, Kind::Pose, env) else { return };
                let mut planner = ir::PlannerChoice::Auto;
                let mut deadline = None;
                let (mut seen_p, mut seen_d): (Option<Span>, Option<Span>) = (None, None);
                for (opt, ospan) in opts {
                    match opt {
                        NavOpt::Planner(p) => {
                            if let Some(prev) = seen_p {
                                self.duplicate("option", &ast::Ident { name: "planner".into(), span: *ospan }, prev);
                                continue;
                            }
                            seen_p = Some(*ospan);
                            match self.eval(&Value::Name(p.clone()), Kind::Word(PLANNERS), &Env::new()) {
                                Ok(Val::Word(w)) => {
                                    planner = match w.as_str() {
                                        "astar" => ir::PlannerChoice::AStar,
                                        "rrt" => ir::PlannerChoice::Rrt,
                                        _ => ir::PlannerChoice::Auto,
                                    }
                                }
                                Ok(_) => {}
                                Err(d) => {
                                    self.diags.push(d);
                                    return;
                                }
                            }
                        }
                        NavOpt::Deadline(v) => {
                            if let Some(prev) = seen_d {
                                self.duplicate("option", &ast::Ident { name: "deadline".into(), span: *ospan }, prev);
                                continue;
                            }
                            seen_d = Some(*ospan);
                            let Some(t) = self.value(v, time, env) else { return };
                            if !self.range(
                                &t,
                                v.span(),
                                |x| x > 0.0 && x <= 3600.0,
                                "a deadline must be more than 0 s and at most 1 hour",
                            ) {
                                return;
                            }
                            deadline = t.num();
                        }
                    }
                }
                let Some(map) = self.needs_map(ctx, s, "navigate") else { return };
                // A symbolic goal (a routine body checked on its own) has nothing more to check.
                let Val::Pose(goal_pose) = g else { return };
                if let Some(map) = map
                    && !self.inside_map(&map, goal_pose, goal.span(), "the goal")
                {
                    return;
                }
                ir::Motion::Navigate { goal: goal_pose, planner, deadline }
            }
            StmtKind::Repeat { count, body, .. } => {
                let Some(n) = self.value(count, Kind::Count, env) else { return };
                let mut inner = state.clone();
                match (&mut ctx.out, n) {
                    (Some(_), Val::Count(n)) => {
                        ctx.trace.push(s.span);
                        for i in 0..n {
                            let before = ctx.out.as_ref().map_or(0, |o| o.len());
                            let mut inner = state.clone();
                            self.block(low, body, env, &mut inner, ctx);
                            let after = ctx.out.as_ref().map_or(0, |o| o.len());
                            if ctx.overflow || (i == 0 && after == before) {
                                break;
                            }
                        }
                        ctx.trace.pop();
                    }
                    _ => {
                        ctx.trace.push(s.span);
                        self.block(low, body, env, &mut inner, ctx);
                        ctx.trace.pop();
                    }
                }
                return;
            }
            StmtKind::GaitSwitch { name } => {
                match self.preset(low, &name.name, &mut Vec::new()) {
                    Some(p) => {
                        state.preset = Some(p);
                        state.overrides.clear();
                        self.set_gait(state);
                    }
                    None => {
                        if !low.defs.gaits.contains_key(&name.name) {
                            let mut d = Diagnostic::error(
                                "E0106",
                                format!("unknown gait `{}`", name.name),
                                name.span,
                                "not defined",
                            );
                            d = match suggest::closest(&name.name, low.defs.gaits.keys().map(String::as_str)) {
                                Some(x) => d.with_help(format!("did you mean `{x}`?")),
                                None => d.with_help(format!("use a gait module first, e.g. `use gait {}`", name.name)),
                            };
                            self.diags.push(d);
                        }
                    }
                }
                return;
            }
            StmtKind::Set { params } => {
                let ov = self.overrides(params, env);
                state.overrides.extend(ov);
                self.set_gait(state);
                return;
            }
            StmtKind::Call { name, args } => {
                self.call(low, s, name, args, env, state, ctx);
                return;
            }
            StmtKind::Unknown { name, .. } => {
                let mut cands: Vec<&str> = COMMANDS.to_vec();
                cands.extend(low.defs.routines.keys().map(String::as_str));
                let mut d =
                    Diagnostic::error("E0101", format!("unknown command `{}`", name.name), name.span, "not a command");
                d = if let Some(x) = suggest::closest(&name.name, cands) {
                    d.with_help(format!("did you mean `{x}`?"))
                } else if FEATURES.contains(&name.name.as_str()) {
                    d.with_help("map features belong inside a `map NAME … { }` block")
                } else {
                    d.with_help(format!("commands are {}", quote_list(COMMANDS)))
                };
                self.diags.push(d);
                return;
            }
        };
        // A motion: work out its gait and emit it.
        let gait = if s.with.is_empty() {
            state.current.clone()
        } else {
            let ov = self.overrides(&s.with, env);
            let mut all = state.overrides.clone();
            all.extend(ov);
            match &state.preset {
                Some(p) => self.build_gait(p, &all),
                None => None,
            }
        };
        if let (Some(out), Some(gait)) = (ctx.out.as_deref_mut(), gait) {
            if out.len() >= self.options.max_statements {
                let outer = ctx.trace.first().copied().unwrap_or(s.span);
                self.diags.push(
                    Diagnostic::error(
                        "E0209",
                        format!("the mission expands to more than {} statements", self.options.max_statements),
                        outer,
                        "expanded from here",
                    )
                    .with_help("lower the repeat counts or split the mission"),
                );
                ctx.overflow = true;
                return;
            }
            out.push(ir::Statement { motion, gait, span: s.span, trace: ctx.trace.clone() });
        }
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn call(
        &mut self,
        low: &mut Lowering<'_>,
        s: &ast::Stmt,
        name: &ast::Ident,
        args: &[ast::Arg],
        env: &Env,
        state: &mut GaitState,
        ctx: &mut Expand<'_>,
    ) {
        let Some(def) = low.defs.routines.get(&name.name).copied() else {
            let mut cands: Vec<&str> = low.defs.routines.keys().map(String::as_str).collect();
            cands.extend(COMMANDS.iter().copied());
            let mut d =
                Diagnostic::error("E0101", format!("unknown routine `{}`", name.name), name.span, "not defined");
            d = match suggest::closest(&name.name, cands) {
                Some(x) => d.with_help(format!("did you mean `{x}`?")),
                None => d.with_help("define it with `routine NAME(…) { … }` or `use` a module that does"),
            };
            self.diags.push(d);
            return;
        };
        if ctx.calls.contains(&name.name) {
            self.diags.push(
                Diagnostic::error(
                    "E0111",
                    format!("routine `{}` calls itself", name.name),
                    name.span,
                    "recursive call",
                )
                .with_related(def.name.span, "routine defined here")
                .with_help("routines are expanded in place, so they cannot recurse; use `repeat N { … }`"),
            );
            return;
        }
        let sig = low.routine_kinds.get(&name.name).cloned().unwrap_or_default();
        let mut bound: Vec<Option<(Val, Span)>> = vec![None; sig.len()];
        let mut ok = true;
        let mut positional = 0;
        for a in args {
            let idx = match &a.name {
                None => {
                    let i = positional;
                    positional += 1;
                    if i >= sig.len() {
                        self.diags.push(
                            Diagnostic::error(
                                "E0107",
                                format!(
                                    "routine `{}` takes {} argument{}, but {} were given",
                                    name.name,
                                    sig.len(),
                                    plural(sig.len()),
                                    args.len()
                                ),
                                a.span,
                                "extra argument",
                            )
                            .with_related(def.header, format!("`{}` defined here", name.name)),
                        );
                        ok = false;
                        continue;
                    }
                    i
                }
                Some(n) => match sig.iter().position(|p| p.0 == n.name) {
                    Some(i) => i,
                    None => {
                        let mut d = Diagnostic::error(
                            "E0102",
                            format!("routine `{}` has no parameter `{}`", name.name, n.name),
                            n.span,
                            "unknown parameter",
                        )
                        .with_related(def.header, format!("`{}` defined here", name.name));
                        if let Some(x) = suggest::closest(&n.name, sig.iter().map(|p| p.0.as_str())) {
                            d = d.with_help(format!("did you mean `{x}`?"));
                        }
                        self.diags.push(d);
                        ok = false;
                        continue;
                    }
                },
            };
            if let Some((_, prev)) = &bound[idx] {
                self.diags.push(
                    Diagnostic::error(
                        "E0105",
                        format!("argument `{}` is given twice", sig[idx].0),
                        a.span,
                        "given again here",
                    )
                    .with_related(*prev, "first given here"),
                );
                ok = false;
                continue;
            }
            let (_, kind, _, decl, _) = &sig[idx];
            match self.eval(&a.value, *kind, env) {
                Ok(v) => bound[idx] = Some((v, a.span)),
                Err(d) => {
                    self.diags.push(d.with_related(*decl, "parameter declared here"));
                    ok = false;
                }
            }
        }
        let mut callee_env = Env::new();
        for (i, (pname, kind, tname, decl, default)) in sig.iter().enumerate() {
            let value = match (&bound[i], default) {
                (Some((v, _)), _) => v.clone(),
                (None, Some(d)) => d.clone(),
                (None, None) => {
                    if ok {
                        self.diags.push(
                            Diagnostic::error(
                                "E0107",
                                format!("missing argument `{pname}` in the call of `{}`", name.name),
                                s.span,
                                format!("`{pname}` not given"),
                            )
                            .with_related(*decl, "parameter declared here")
                            .with_help(format!("pass it: `{}({pname}: …)`", name.name)),
                        );
                    }
                    ok = false;
                    Val::Sym
                }
            };
            callee_env.insert(pname.clone(), Binding { kind: *kind, type_name: tname.clone(), decl: *decl, value });
        }
        if !ok || ctx.out.is_none() {
            return;
        }
        ctx.calls.push(name.name.clone());
        ctx.trace.push(s.span);
        let mut inner = state.clone();
        self.block(low, &def.body, &callee_env, &mut inner, ctx);
        ctx.trace.pop();
        ctx.calls.pop();
    }
}

/// Where expanded statements go, and the call sites on the way.
pub(super) struct Expand<'o> {
    /// `None` while a routine body is checked on its own.
    pub(super) out: Option<&'o mut Vec<ir::Statement>>,
    pub(super) trace: Vec<Span>,
    pub(super) calls: Vec<String>,
    /// The mission's map: `None` in a routine checked on its own; `Some(None)` for a mission without one.
    pub(super) has_map: Option<Option<(ir::MapDecl, Span)>>,
    pub(super) overflow: bool,
}
