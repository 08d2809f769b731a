:- module(tsrrlca, []).
:- reexport(discretization).
:- reexport(frame_facts).
:- reexport(rstate).
:- reexport(trace_db).
:- reexport(similar).

/** <module> TS-RRLCA in Prolog: the r-state predicates and the trace DB

Load this file to have every public predicate of the relational layer:

  - module `discretization`: the paper's tables for angles, distances, wall lengths,
    speeds and turns;
  - module `frame_facts`: the facts of the current frame (set_frame/1);
  - module `rstate`: place/1, doors_detected/1, walls_detected/1, corners_detected/1,
    obstacles_detected/1, goal_position/1, goal_reached/1, go/2, turn/2, rstate/1,
    raction/1 and the canonical key rstate_key/2;
  - module `trace_db`: the persistent DB of r-state/r-action registers;
  - module `similar`: the most similar known r-state (most_similar_rstate/4).

```
$ swipl prolog/tsrrlca.pl
?- set_frame(frame([landmark(0.92, -17.6, 4.8, r), landmark(1.62, -7.54, 3.0, l)],
                   'in-room', robot(0.0, 0.0, 0.0), goal(5.0, -3.0),
                   odometry(0.0, -92.0))),
   doors_detected(Doors).
Doors = [[front, close, -12.57, 1.27]].
```
*/
