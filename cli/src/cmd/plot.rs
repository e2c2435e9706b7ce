//! `thbipc plot MISSION.walk -o DIR`: SVG figures of each mission. The footstep figure
//! (`<mission>-footsteps.svg`: map, start, goals, numbered footsteps; for a failed plan the
//! explored states and where the search stopped) comes from `compiler::footstep::plot_plan_svg`;
//! this command only reads, plans and writes. A rejected plan still gets its figure (exit 1).
//! When the plan succeeds, the gait figures of `compiler::gait::svg` follow (`<mission>-gait_*.svg`:
//! the paper's Figs. 6–10 and the ZMP over the support polygons), from the same plan.

use super::check::{check_one, print_diagnostics};
use super::{EXIT_OK, EXIT_REJECTED, EXIT_USAGE};
use crate::Format;
use compiler::footstep::{FootstepParams, PlanOptions, plan_mission_detailed, plot_plan_svg};
use compiler::gait::svg::figures;
use compiler::pipeline::{CompileOptions, compile_plan};
use compiler::robot::Model;
use compiler::world::GridMap;
use language::Diagnostic;
use std::path::Path;

pub fn run(file: &Path, output: &Path, format: Format) -> u8 {
    let (db, program, diags) = match check_one(file) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("thbipc: cannot read {}: {e}", file.display());
            return EXIT_USAGE;
        }
    };
    let Some(program) = program.filter(|_| !diags.iter().any(Diagnostic::is_error)) else {
        print_diagnostics(&db, &diags, format);
        return EXIT_REJECTED;
    };
    if let Err(e) = std::fs::create_dir_all(output) {
        eprintln!("thbipc plot: cannot create {}: {e}", output.display());
        return EXIT_USAGE;
    }
    let mut all = diags;
    let mut rejected = false;
    for mission in &program.missions {
        let model = match Model::load(&mission.robot) {
            Ok(m) => m,
            Err(e) => {
                all.push(e.to_diagnostic(mission.robot_span));
                rejected = true;
                continue;
            }
        };
        let params = FootstepParams::from_model(&model);
        let map = match &mission.map {
            Some(decl) => match GridMap::from_decl(decl, &|p: &Path| std::fs::read(p)) {
                Ok(m) => m,
                Err(d) => {
                    all.push(d);
                    rejected = true;
                    continue;
                }
            },
            None => GridMap::flat(),
        };
        let outcome = plan_mission_detailed(mission, &map, &params, &PlanOptions::default());
        rejected |= outcome.diagnostics.iter().any(Diagnostic::is_error);
        let svg = plot_plan_svg(&map, mission, &outcome, &params);
        let path = output.join(format!("{}-footsteps.svg", mission.name));
        if let Err(e) = std::fs::write(&path, svg) {
            eprintln!("thbipc plot: cannot write {}: {e}", path.display());
            return EXIT_USAGE;
        }
        println!("{}", path.display());
        let planned = !outcome.diagnostics.iter().any(Diagnostic::is_error);
        all.extend(outcome.diagnostics);
        if !planned {
            continue;
        }
        let options = CompileOptions::default();
        match compile_plan(&db, &model, mission, &outcome.plan, &|x, y| map.height_at(x, y), &options) {
            Ok(compiled) => {
                for (name, svg) in figures(&model, &compiled.timeline, &compiled.motion) {
                    let path = output.join(format!("{}-{name}", mission.name));
                    if let Err(e) = std::fs::write(&path, svg) {
                        eprintln!("thbipc plot: cannot write {}: {e}", path.display());
                        return EXIT_USAGE;
                    }
                    println!("{}", path.display());
                }
                all.extend(compiled.warnings);
            }
            Err(ds) => {
                rejected = true;
                all.extend(ds);
            }
        }
    }
    print_diagnostics(&db, &all, format);
    if rejected { EXIT_REJECTED } else { EXIT_OK }
}
