# The claims ledger: every claim of Ugur et al., ICRA 2007 (abstract, Sec. III-V, Table I,
# Figs. 4-6) and of the ICDL 2007 sequel tested in notebook 07, each with the rule that
# judges it, fixed here before the numbers (traversa/reporting/claims.py interprets it;
# `python -m traversa.reporting.claims` writes reports/claims.md and
# reports/metrics/claims.json).
#
# value / show / a rule's operands: {path, map, reduce, factor, label, unit}
#   path: <metrics file stem>.<key>... ; `.*` every value, `[*]` every item,
#         `[key=value,...]` the items holding those values
#   map: applied to each value found (claims_rules.MAPS); reduce: one|min|max|mean|sum|count|span
# rule kinds: at_least (value >= threshold), at_most (value <= threshold),
#   beats_baseline (value > baseline + margin), within (|value - target| <= tol),
#   equals, all_of (several of these: all hold -> reproduced, some -> partly, none -> not
#   reproduced), not_testable (why).
# A source the metrics do not hold gives "not testable here: metric not yet produced".
claims:
  # -- 01: perception ------------------------------------------------------------------
  - id: C1
    section: "01"
    place: Sec. IV-A
    quote: "total number of features computed over a downscaled range image is 900 x (3 + 2 x 18) = 35100"
    claim: features per range image
    paper: "35100"
    measured: the feature vector's length
    value: {path: class_balance.n_features, unit: count}
    rule: {kind: equals, expected: 35100}
  - id: C2
    section: "01"
    place: Sec. IV-A, Fig. 3
    quote: "The robot is provided with seven simple hand-coded actions"
    claim: actions learned, one model each
    paper: "7"
    measured: actions with a class balance
    value: {path: class_balance.afforded_share.*, reduce: count, unit: count}
    rule: {kind: equals, expected: 7}
  - id: C3
    section: "01"
    place: Sec. V-A
    quote: "the result of the executed action (success or failure) are recorded"
    claim: class balance of the recorded episodes
    paper: not given
    measured: share of episodes each action is afforded, and the majority answer it allows
    show:
      - {path: class_balance.afforded_share.*, reduce: span, unit: pct, label: afforded}
      - {path: class_balance.afforded_share.*, map: majority_of_share, reduce: span, unit: pct, label: majority answer}
    rule:
      kind: not_testable
      why: the paper gives no class balance to compare with; every accuracy below is read against the majority answer shown here

  # -- 02: learning --------------------------------------------------------------------
  - id: C4
    section: "02"
    place: Sec. V-A, Sec. VI
    quote: "prediction accuracy ... within the range of [93.0%, 95.1%]"
    claim: test accuracy per action
    paper: 93.0-95.1%
    measured: worst action's test accuracy (one split); each action's gain over its majority answer
    value: {path: "learning.actions[*].test_accuracy", reduce: min, unit: pct, label: worst}
    show:
      - {path: "learning.actions[*].test_accuracy", reduce: span, unit: pct, label: accuracy}
      - {path: "learning.actions[*].confusion", map: majority_of_confusion, reduce: span, unit: pct, label: majority answer}
      - {path: "learning.actions[*].balanced_accuracy", reduce: span, unit: pct, label: balanced}
    rule:
      kind: all_of
      conditions:
        - {kind: at_least, threshold: 0.92, label: "worst >= 93.0% - 1 point"}
        - kind: at_least
          label: worst gain over the majority answer >= 5 points
          value: {path: "learning.actions[*]", map: gain_over_majority, reduce: min, unit: pp}
          threshold: 0.05
  - id: C5
    section: "02"
    place: Sec. V-A
    quote: "within the range of [93.0%, 95.1%]"
    claim: the same where the classes balance (reach 1.3 m)
    paper: 93.0-95.1%
    measured: test accuracy at the scene reach whose afforded share is nearest one half
    value: {path: "learning.scene_sweep[distance_max_m=1.3].test_accuracy", unit: pct, label: accuracy}
    show:
      - {path: "learning.scene_sweep[distance_max_m=1.3].afforded_share", unit: pct, label: afforded}
      - {path: "learning.scene_sweep[distance_max_m=1.3].majority_accuracy", unit: pct, label: majority answer}
      - {path: "learning.scene_sweep[distance_max_m=1.3].balanced_accuracy", unit: pct, label: balanced}
    rule:
      kind: all_of
      conditions:
        - {kind: at_least, threshold: 0.92, label: "accuracy >= 93.0% - 1 point"}
        - kind: beats_baseline
          label: beats the majority answer by 5 points
          baseline: {path: "learning.scene_sweep[distance_max_m=1.3].majority_accuracy", label: majority answer, unit: pct}
          margin: 0.05
  - id: C6
    section: "02"
    place: Sec. V-A, abstract
    quote: "100 - 400 features among 35100 ... at most, 1.1%"
    claim: features kept per action (ReliefF threshold)
    paper: 100-400, at most 1.1%
    measured: features kept per action, one split
    value: {path: "learning.actions[*].n_selected", reduce: span, unit: count, label: kept}
    show:
      - {path: "learning.actions[*].share_selected", reduce: max, unit: pct, label: at most}
    rule:
      kind: all_of
      conditions:
        - {kind: at_least, value: {path: "learning.actions[*].n_selected", reduce: min, unit: count}, threshold: 100, label: fewest}
        - {kind: at_most, value: {path: "learning.actions[*].n_selected", reduce: max, unit: count}, threshold: 400, label: most}
        - {kind: at_most, value: {path: "learning.actions[*].share_selected", reduce: max, unit: pct}, threshold: 0.011, label: largest share}

  # -- 03: relevant grids --------------------------------------------------------------
  - id: C7
    section: "03"
    place: Sec. V-A, Fig. 4
    quote: "they shift from left to right with the direction of movement"
    claim: relevant grids shift with the heading
    paper: left to right
    measured: rank correlation of heading and the relevant grids' mean fan angle
    value: {path: relevant_grids.heading_vs_grid_angle_rank_correlation, label: rank correlation}
    rule: {kind: at_least, threshold: 0.9}
  - id: C8
    section: "03"
    place: Sec. V-A, Fig. 4
    quote: "resulting distributions of the relevant grids are not compact"
    claim: relevant grids are not compact
    paper: not compact
    measured: 4-connected components of each action's relevant grids, mean over actions
    value: {path: relevant_grids.compactness.mean_components.four_connected, label: components}
    show:
      - {path: relevant_grids.compactness.mean_components.eight_connected, label: 8-connected}
    rule: {kind: at_least, threshold: 2}
  - id: C9
    section: "03"
    place: Sec. V-A, Fig. 4
    quote: "they are not symmetrical for (different) symmetrical actions"
    claim: symmetric actions see asymmetric grids
    paper: not symmetrical
    measured: largest relative difference of relevant-grid counts over the left/right pairs (counts, not positions)
    value: {path: relevant_grids.actions, map: pair_asymmetry, unit: pct, label: largest difference}
    rule: {kind: at_least, threshold: 0.2}
  - id: C10
    section: "03"
    place: Sec. V-A
    quote: "features ... related to the shape in vertical axis are found to be more important"
    claim: phi (vertical) matters more than theta
    paper: "yes"
    measured: phi's share of the kept phi + theta features, counting only grids where theta exists
    value: {path: relevant_grids.phi_theta.phi_share_where_theta_exists, unit: pct, label: phi's share}
    show:
      - {path: relevant_grids.selected_by_channel.phi, unit: count, label: phi kept (all grids)}
      - {path: relevant_grids.selected_by_channel.theta, unit: count, label: theta kept}
    rule: {kind: beats_baseline, baseline: 0.5}

  # -- 04: wandering and economy --------------------------------------------------------
  - id: C11
    section: "04"
    place: Abstract, Sec. V-B, Fig. 5
    quote: "the robot can wander around avoiding contact with non-traversable objects"
    claim: the paper's robot (Fig. 3's loop as written) wanders
    paper: shown, not measured
    measured: stops at objects and distance per 80-action run, variant affordance_as_paper
    value: {path: wandering.variants.affordance_as_paper.stops.mean, unit: count, label: stops}
    show:
      - {path: wandering.variants.affordance_as_paper.distance_m.mean, unit: m}
    rule:
      kind: all_of
      conditions:
        - kind: at_most
          threshold: {path: wandering.controllers.random.stops.mean, factor: 0.5, label: half of random's stops, unit: count}
        - kind: at_least
          value: {path: wandering.variants.affordance_as_paper.distance_m.mean, unit: m}
          threshold: {path: wandering.controllers.obstacle_avoidance.distance_m.mean, label: obstacle avoidance, unit: m}
  - id: C12
    section: "04"
    place: Abstract, Sec. V-B, Fig. 5
    quote: "the robot can wander around avoiding contact with non-traversable objects"
    claim: the deployed robot (four deviations) wanders
    paper: shown, not measured
    measured: stops at objects per run against random actions and the oracle (the physics' own answer)
    value: {path: wandering.controllers.affordance.stops.mean, unit: count, label: stops}
    show:
      - {path: wandering.controllers.affordance.distance_m.mean, unit: m}
      - {path: wandering.controllers.random.stops.mean, unit: count, label: random stops}
      - {path: wandering.controllers.oracle.stops.mean, unit: count, label: oracle stops}
    rule:
      kind: all_of
      conditions:
        - kind: at_most
          threshold: {path: wandering.controllers.random.stops.mean, factor: 0.5, label: half of random's, unit: count}
        - kind: at_most
          threshold: {path: wandering.controllers.oracle.stops.mean, factor: 2, label: twice the oracle's, unit: count}
  - id: C13
    section: "04"
    place: Abstract, Sec. V-B
    quote: "moving over traversable objects ... rolling them out of its way"
    claim: the deployed robot pushes what rolls
    paper: shown, not measured
    measured: objects set in motion per run, against the oracle's
    value: {path: wandering.controllers.affordance.pushes.mean, unit: count, label: pushes}
    show:
      - {path: wandering.controllers.oracle.pushes.mean, unit: count, label: oracle}
    rule:
      kind: at_least
      threshold: {path: wandering.controllers.oracle.pushes.mean, factor: 0.5, label: half the oracle's, unit: count}
  - id: C14
    section: "04"
    place: Sec. V-B, Fig. 3
    quote: "If none of the actions are afforded ... it makes a random turn"
    claim: Fig. 3's loop needs none of the four deviations
    paper: the loop as written
    measured: stops when one deviation (experience, margin, veto, turns) is removed from the deployed robot, the worst of the four
    value: {path: wandering.deviations.*.removed_from_deployed.stops, map: mean_of_spread, reduce: max, unit: count, label: stops}
    show:
      - {path: wandering.deviations.*.added_to_paper.stops, map: mean_of_spread, reduce: min, unit: count, label: best one added to the paper's}
    rule:
      kind: at_most
      threshold: {path: wandering.controllers.random.stops.mean, factor: 0.5, label: half of random's stops, unit: count}
  - id: C15
    section: "04"
    place: Sec. VI
    quote: "saves the time 76.6% in scanning"
    claim: relevant-only perception saves scan time
    paper: "76.6%"
    measured: the share of the full scan not cast, counted (not timed) per request and per decision (all its requests), as rays of the simulator and as rows a pitching scanner could skip
    value: {path: economy.deterministic.per_request.ray_saving, unit: pct, label: rays per request}
    show:
      - {path: economy.deterministic.per_decision.ray_saving, unit: pct, label: rays per decision}
      - {path: economy.deterministic.scan_rows.per_request_saving, unit: pct, label: rows per request}
      - {path: economy.deterministic.scan_rows.per_decision_saving, unit: pct, label: rows per decision}
      - {path: economy.scan_time_saving, unit: pct, label: timed per request}
    rule:
      kind: all_of
      conditions:
        - {kind: at_least, threshold: 0.746, label: "rays per request >= 76.6% - 2 points"}
        - {kind: at_least, value: {path: economy.deterministic.per_decision.ray_saving, unit: pct}, threshold: 0.746, label: rays per decision}
        - {kind: at_least, value: {path: economy.deterministic.scan_rows.per_request_saving, unit: pct}, threshold: 0.746, label: rows per request}
  - id: C16
    section: "04"
    place: Sec. VI
    quote: "81% in feature processing"
    claim: relevant-only perception saves feature time
    paper: "81%"
    measured: the share of the image's grids whose features are not computed, counted per request and per decision
    value: {path: economy.deterministic.per_request.grid_saving, unit: pct, label: grids per request}
    show:
      - {path: economy.deterministic.per_decision.grid_saving, unit: pct, label: grids per decision}
      - {path: economy.feature_time_saving, unit: pct, label: timed per request}
    rule:
      kind: all_of
      conditions:
        - {kind: at_least, threshold: 0.79, label: "grids per request >= 81% - 2 points"}
        - {kind: at_least, value: {path: economy.deterministic.per_decision.grid_saving, unit: pct}, threshold: 0.79, label: grids per decision}

  # -- 05: novel objects -----------------------------------------------------------------
  - id: C17
    section: "05"
    place: Sec. V-C, Table I
    quote: "As shown in cases 1, 2, 3, and 6 ... the model predicts same affordance on all objects"
    claim: one-class cases predict it everywhere
    paper: cases 1, 2, 3, 6
    measured: the cases whose model is a constant
    value: {path: generalization.pattern.one_class_cases}
    rule: {kind: equals, expected: {path: generalization.pattern.paper_one_class_cases, label: the paper's}}
  - id: C18
    section: "05"
    place: Sec. V-C, Table I
    quote: "able to predict the affordances of all other object types ... with high accuracy"
    claim: novel types predicted well (both classes seen)
    paper: 83.8-100%
    measured: accuracy on object types not trained on, in the cases that saw both classes
    value: {path: generalization.pattern.novel_type_accuracy_%.min, unit: pct100, label: worst}
    show:
      - {path: generalization.pattern.novel_type_accuracy_%.mean, unit: pct100, label: mean}
    rule:
      kind: all_of
      conditions:
        - {kind: at_least, threshold: 83.8, label: "worst >= the paper's lowest"}
        - {kind: at_least, value: {path: generalization.pattern.novel_type_accuracy_%.mean, unit: pct100}, threshold: 83.8, label: mean}
  - id: C19
    section: "05"
    place: Table I
    quote: "GENERALIZATION PERFORMANCE OF THE LEARNED MODEL"
    claim: Table I cell by cell
    paper: Table I
    measured: absolute difference to the paper's 60 cells (points), mean and worst
    value: {path: "generalization.cases[*].accuracy_%.*", map: abs_diff_to_paper, reduce: mean, unit: points, label: mean}
    show:
      - {path: "generalization.cases[*].accuracy_%.*", map: abs_diff_to_paper, reduce: max, unit: points, label: worst}
    rule:
      kind: all_of
      conditions:
        - {kind: at_most, threshold: 5, label: mean}
        - {kind: at_most, value: {path: "generalization.cases[*].accuracy_%.*", map: abs_diff_to_paper, reduce: max, unit: points}, threshold: 15, label: worst cell}
  - id: C20
    section: "05"
    place: Table I, case 2 (as NOTES.md restores it)
    quote: "sphere | 0 | 100 | 0 | 46.6"
    claim: share of lying cylinders that roll
    paper: "46.6%"
    measured: afforded share of the lying cylinders (forward)
    value: {path: generalization.pattern.afforded_share_%.cylinder_lying, unit: pct100, label: rolling}
    rule: {kind: within, target: 46.6, tol: 10}

  # -- 06: the real robot ------------------------------------------------------------------
  - id: C21
    section: "06"
    place: Sec. V-D, Fig. 6
    quote: "Kurt3D was able to eliminate the non-afforded actions"
    claim: Fig. 6 placements, simulated reality profile
    paper: shown on Kurt3D
    measured: accuracy over the placements and actions (deployed models), reality profile
    value: {path: "sim_to_real.deployed[world=reality,group=fig6].deployed", unit: pct, label: deployed}
    show:
      - {path: sim_to_real.fig6.reality.accuracy, unit: pct, label: scenes-only models}
      - {path: "sim_to_real.deployed[world=reality,group=fig6].majority", unit: pct, label: majority answer}
      - {path: "sim_to_real.deployed[world=training,group=fig6].deployed", unit: pct, label: training world}
    rule:
      kind: all_of
      conditions:
        - {kind: at_least, threshold: 0.9}
        - kind: beats_baseline
          baseline: {path: "sim_to_real.deployed[world=reality,group=fig6].majority", label: majority answer, unit: pct}
          margin: 0.05
  - id: C22
    section: "06"
    place: Sec. V-D
    quote: "office environment objects like trash bins and PC cases"
    claim: office objects never seen in training
    paper: correctly perceived
    measured: accuracy of the deployed models on the action in play (the office object on its heading; masses on both sides of what the drive pushes), in the reality profile, against the majority answer
    value: {path: sim_to_real.office.reality.in_play.deployed.accuracy, unit: pct, label: deployed}
    show:
      - {path: sim_to_real.office.reality.in_play.deployed.majority, unit: pct, label: majority answer}
      - {path: sim_to_real.office.reality.in_play.deployed.balanced_accuracy, unit: pct, label: balanced}
      - {path: sim_to_real.office.reality.in_play.scenes_only.accuracy, unit: pct, label: scenes-only models}
      - {path: "sim_to_real.deployed[world=reality,group=office].deployed", unit: pct, label: all actions}
    rule:
      kind: beats_baseline
      baseline: {path: sim_to_real.office.reality.in_play.deployed.majority, label: majority answer, unit: pct}
  - id: C23
    section: "06"
    place: Sec. V-D
    quote: "the robot was able to correctly perceive the affordances of these objects"
    claim: real-format scans' decisions agree with the physics
    paper: correctly perceived
    measured: agreement of the real-scan path's decisions with the physics' outcomes
    value: {path: sim_to_real.real_scans.agreement_with_truth, unit: pct, label: agreement}
    show:
      - {path: sim_to_real.real_scans.level_scan_agreement_with_truth, unit: pct, label: level scan}
    rule: {kind: at_least, threshold: 0.9}
  - id: C24
    section: "06"
    place: Abstract, Sec. V-D
    quote: "The experiments are conducted both using a physics-based simulator and on a real robot"
    claim: on a real robot (Kurt3D, its scanner)
    paper: shown on Kurt3D
    measured: nothing here
    rule:
      kind: not_testable
      why: no Kurt3D here; C21-C23 use a simulated reality profile and real-format scans of simulated scenes

  # -- 07: curiosity (ICDL 2007 sequel) ---------------------------------------------------
  - id: C25
    section: "07"
    place: ICDL 2007 (our reading, docs/curiosity.md)
    quote: "paraphrase, the sequel's text is not here: curiosity needs fewer interactions for about the same accuracy"
    claim: curiosity learns with fewer interactions
    paper: fewer (no numbers)
    measured: interactions per action to come within one point of the full-data accuracy, headline configuration
    value: {path: curiosity.budget_within_1pt.curiosity, unit: count, label: curiosity}
    show:
      - {path: curiosity.budget_within_1pt.random, unit: count, label: random}
      - {path: curiosity.full_data_accuracy, unit: pct, label: full data}
    rule:
      kind: all_of
      conditions:
        - {kind: at_most, threshold: {path: curiosity.budget_within_1pt.random, label: random's, unit: count}, label: no more than random}
        - {kind: at_most, threshold: {path: curiosity.budget_within_1pt.random, factor: 0.5, label: half random's, unit: count}, label: half}
  - id: C26
    section: "07"
    place: ICDL 2007 (our reading, docs/curiosity.md)
    quote: "paraphrase: interacting only inside the curiosity band learns more per interaction"
    claim: at the same budget, curiosity beats random choice
    paper: "yes"
    measured: final accuracy of one curiosity pass minus random choice's at as many interactions (headline configuration)
    value: {path: curiosity, map: headline_gain, unit: pp, label: gain}
    rule: {kind: beats_baseline, baseline: 0.0}
  - id: C27
    section: "07"
    place: ICDL 2007 (our reading, docs/curiosity.md)
    quote: "paraphrase: one SVM per action, each learned so"
    claim: every action's model learns so
    paper: "yes"
    measured: share of actions whose curiosity learner comes within one point (headline configuration)
    value: {path: curiosity, map: headline_share_within, unit: pct, label: actions}
    rule: {kind: at_least, threshold: 1.0}
  - id: C28
    section: "07"
    place: ICDL 2007 (our reading, docs/curiosity.md)
    quote: "paraphrase: the sequel learns on the real robot"
    claim: curiosity on the real robot
    paper: the real robot
    measured: the learner against the simulated live world (Gymnasium traversa/Scene-v0)
    show:
      - {path: curiosity.live.interactions, unit: count, label: live interactions}
      - {path: curiosity.live.as_recorded, unit: bool, label: as recorded}
      - {path: class_balance.afforded_share.*, map: majority_of_share, reduce: span, unit: pct, label: majority answer}
    rule:
      kind: not_testable
      why: no real robot here; the live run is the simulator answering as recorded, against the majority answer shown

  # -- 08: learning while wandering (the paper's thesis carried onto the robot's own runs) -
  - id: C29
    section: "08"
    place: Sec. I, Sec. VI
    quote: "automatically learn the traversability affordance from the robot's interactions with the world"
    claim: learning from its own wandering improves the robot
    paper: not tried
    measured: stops and distance of the deployed controller after the last privileged round, against the oracle and today's robot, over the final rooms (04's rooms and the next of their stream)
    value: {path: learning_while_wandering.final.privileged.stops, unit: count, label: stops}
    show:
      - {path: learning_while_wandering.final.privileged.labelled_states, unit: count, label: states labelled}
      - {path: learning_while_wandering.final.privileged.distance_m, unit: m, label: distance}
      - {path: learning_while_wandering.final.oracle.stops, unit: count, label: oracle stops}
      - {path: learning_while_wandering.final.deployed.stops, unit: count, label: today's robot}
      - {path: learning_while_wandering.final.random_walks_privileged.stops, unit: count, label: random walks as many states}
    rule:
      kind: all_of
      conditions:
        - kind: at_most
          label: stops <= twice the oracle's
          threshold: {path: learning_while_wandering.final.oracle.stops, factor: 2, label: twice the oracle's, unit: count}
        - kind: at_least
          label: distance >= today's robot's
          value: {path: learning_while_wandering.final.privileged.distance_m, unit: m}
          threshold: {path: learning_while_wandering.final.deployed.distance_m, label: today's robot, unit: m}
  - id: C30
    section: "08"
    place: Sec. I, Sec. III
    quote: "It perceives the environment, executes an action, and records the result"
    claim: so does one outcome per state, as a real robot records
    paper: not tried
    measured: stops after the last one-outcome checkpoint, against today's robot and random walks with one outcome each at the same budget, over the final rooms (04's rooms and the next of their stream)
    value: {path: learning_while_wandering.final.one_outcome.stops, unit: count, label: stops}
    show:
      - {path: learning_while_wandering.final.one_outcome.steps, unit: count, label: steps}
      - {path: learning_while_wandering.final.random_walks.stops, unit: count, label: random walks}
      - {path: learning_while_wandering.final.deployed.stops, unit: count, label: today's robot}
    rule:
      kind: all_of
      conditions:
        - kind: at_most
          label: stops <= today's robot's
          threshold: {path: learning_while_wandering.final.deployed.stops, label: today's robot, unit: count}
        - kind: at_most
          label: fewer stops than random walks
          threshold: {path: learning_while_wandering.final.random_walks.stops, label: random walks, unit: count}
