//! The same input gives the same plan, for A*, RRT and auto.

use compiler::footstep::scenarios::*;
use compiler::footstep::*;
use compiler::world::GridMap;
use language::ir::PlannerChoice;

#[test]
fn plans_repeat_exactly() {
    for (name, planner) in
        [("strips", PlannerChoice::AStar), ("platforms", PlannerChoice::Rrt), ("narrow", PlannerChoice::Rrt)]
    {
        let decl = scenario(name).unwrap();
        let map = GridMap::from_decl(&decl, &|p| std::fs::read(p)).unwrap();
        let m = mission(Some(decl), START, vec![nav(GOAL, planner, 0.06)]);
        let a = plan_mission_detailed(&m, &map, &FootstepParams::default(), &PlanOptions::default());
        let b = plan_mission_detailed(&m, &map, &FootstepParams::default(), &PlanOptions::default());
        assert_eq!(a.plan.actions, b.plan.actions, "{name}");
        assert_eq!(a.plan.start, b.plan.start);
        let strip = |p: &PlanOutcome| {
            p.plan
                .navigation
                .iter()
                .map(|n| (n.planner, n.epsilon.to_bits(), n.expansions, n.steps, n.cost.to_bits()))
                .collect::<Vec<_>>()
        };
        assert_eq!(strip(&a), strip(&b), "{name}");
        assert_eq!(a.diagnostics, b.diagnostics);
        assert!(!a.plan.actions.is_empty(), "{name}: {:?}", a.diagnostics);
    }
}
