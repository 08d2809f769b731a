:- module(rstate,
          [ place/1,                    % ?Place
            door/2,                     % ?Right, ?Left
            discontinuity_sweep/1,      % -Discontinuities
            plausible_door/2,           % +Right, +Left
            doors_detected/1,           % -Doors
            walls_detected/1,           % -Walls
            corners_detected/1,         % -Corners
            obstacles_detected/1,       % -Obstacles
            goal_polar/2,               % -AngleDeg, -Distance
            goal_position/1,            % -GoalPosition
            goal_reached/1,             % ?Reached
            go/2,                       % ?Go, -Speed
            turn/2,                     % ?Turn, -AngleDeg
            rstate/1,                   % -RState
            rstate_term/8,              % ?RState, ?Place, ..., ?Reached
            raction/1,                  % -RAction
            rstate_key/2,               % +RState, -Key
            rstate_key/3,               % +Kinds, +RState, -Key
            rstate_key_hash/2,          % +Key, -Hash
            raction_key/2,              % +RAction, -Key
            rstate_canonical/2,         % +RState0, -RState
            same_rstate/2,              % +RState1, +RState2
            key_element_spec/3,         % ?Spec, ?Kind, ?Limit
            key_element_spec/4,         % +Spec, -Kind, -Limit, -Orientations
            key_elements/1,             % -Kinds
            checked_key_elements/2      % +Kinds0, -Kinds
          ]).
% Arithmetic compiled to virtual-machine instructions in this file (the flag is scoped to
% the file): the same functions on the same numbers, without a call to is/2 and the
% comparisons each (they are most of a frame's r-state).
:- set_prolog_flag(optimise, true).
:- use_module(library(error), [must_be/2, domain_error/2]).
:- use_module(library(lists), [append/3, memberchk/2, member/2, max_member/2]).
:- use_module(library(apply), [maplist/3, foldl/4]).
:- use_module(library(sort), [predsort/3]).
:- use_module(library(settings), [setting/4, setting/2]).
:- use_module(setting_cache, [cached_setting/2]).
:- use_module(frame_facts,
              [ frame_loaded/0,
                frame_landmark/5,
                frame_landmarks/1,
                frame_place/1,
                frame_robot_pose/3,
                frame_goal/2,
                frame_odometry/2,
                frame_wall_segment/5,
                place_name/1
              ]).
:- use_module(discretization,
              [ orientation/2,
                distance_description/2,
                wall_length/2,
                go_description/2,
                turn_description/2,
                wrap_degrees/2,
                round_value/2,
                point_description/3,
                orientation_name/1,
                distance_name/1,
                wall_length_name/1,
                go_name/1,
                turn_name/1
              ]).

/** <module> Relational states and actions (Section 4 of the paper)

The predicates of an r-state and an r-action, as relations over the facts of the current
frame (module `frame_facts`).  Each returns the nominal descriptions and, like Table 2 of
the paper, the numeric values (rounded to two decimals) of every detected element:

  - place(Place)
  - doors_detected([[Orientation, Distance, AngleDeg, Metres], ...])
  - walls_detected([[Orientation, Distance, Length, AngleDeg, Metres], ...])
  - corners_detected([[Orientation, Distance, AngleDeg, Metres], ...])
  - obstacles_detected([[Orientation, Distance, AngleDeg, Metres], ...])
  - goal_position([Orientation, Distance])
  - goal_reached(true or false)
  - go(Go, Speed) and turn(Turn, AngleDeg), from the odometer

Elements are listed in the order of their landmarks in the frame (doors: in the order of
their right discontinuity by bearing).  The nominal values come from the unrounded
numbers; rounding is for the reported values only.

An r-state is the conjunction of the seven r-state predicates, an r-action that of go/2
and turn/2; both are ground terms that are true of the frame they describe:

```
?- rstate(S), call(S).
S = (place('in-room'), doors_detected([[front, close, -12.57, 1.27]]), ...).
```

Two r-states are *the same r-state* (Section 6: "the same r-state description, i.e. the
same discretized values") when their keys are identical: rstate_key/2 keeps only the
nominal descriptions and sorts each predicate's list, so the key does not depend on the
order in which landmarks were found; it keeps duplicates (a multiset), so that registers
sharing a key have the same number of doors, which the triangulation of Section 6 pairs
one to one.

Which elements enter the key is a list of specifications, passed to rstate_key/3 (a
trace DB keys its registers on the list its journal records; rstate_key/2 takes the
setting `key_elements`, the default of an interactive session): a
kind (`doors`, `walls`, `corners`, `obstacles`) puts every element of that kind in the key;
`'Kind@Distance'` only those at that distance class or closer (`'walls@hit'`: the walls the
robot touches).  By default the key holds every door and the walls and obstacles at `hit`
distance: place, doors, goal position, goal reached, and what the robot is running into,
decide the r-state.  The other walls, corners and obstacles are still described in every
r-state (with their numeric values, for the triangulation of stage 2) but do not split it.
With all four kinds in full, nearly every pose of a map is an r-state of its own (4,758
distinct over 5,000 random poses of Map 1, against the paper's 655), no r-state recurs
between buildings, and neither learning nor transfer is possible; `docs/relational.md` gives
the measurements behind the default.
*/

:- setting(key_elements, list(atom), [doors, 'walls@hit', 'obstacles@hit'],
           'The elements whose nominal descriptions make the r-state key: Kind or Kind@Distance').
:- setting(door_min_width, between(0.0, 100.0), 0.5,
           'Narrowest gap (m) between the jambs of a door').
:- setting(door_max_width, between(0.0, 100.0), 1.4,
           'Widest gap (m) between the jambs of a door').
:- setting(door_jamb_reach, between(0.0, 100.0), 0.15,
           'A wall segment with an end this close (m) to a jamb ends at that jamb').
:- setting(door_wall_angle, between(0.0, 90.0), 25.0,
           'A wall segment ending at a jamb runs within this angle (degrees) of the door line').
:- setting(goal_reached_radius, between(0.0, 100.0), 0.5,
           'The goal is reached within this distance (m)').

%!  place(?Place) is semidet.
%
%   Place is the robot's place in the current frame: `'in-room'`, `'in-door'`,
%   `'in-corridor'` or `'in-intersection'`.

place(Place) :-
    frame_place(Place).

%!  door(?Right, ?Left) is nondet.
%
%   Right and Left, both `discontinuity(Kind, Index, Metres, AngleDeg)` of the current
%   frame, make a door: a right discontinuity (`r`) followed by a left one (`l`).  The
%   laser meets the discontinuities from right to left (discontinuity_sweep/1); every `r`
%   opens a candidate door, and an `l` closes the most recently opened candidate that is
%   still open and makes a plausible door with it (plausible_door/2: jambs 0.5 to 1.4 m
%   apart, in line with the walls that end at them).  Closing a door drops the
%   candidates opened inside it, whose other side the door's jamb hides.
%
%   So every `r` and every `l` belongs to one door at most, the `r l l` of Table 1 is one
%   door, and a door seen through another door (`r r l l`) gives both.  Equivalently:
%   Left closes Right when they make a plausible door, no door closes between them whose
%   `r` is Right or one met before it, and no `r` met between them that is still open
%   makes a plausible door with Left.

door(Right, Left) :-
    door_rules(Rules),
    discontinuity_sweep(Discontinuities),
    append(Swept, [Left|_], Discontinuities),
    Left = discontinuity(l, _, _, _),
    open_candidates(Rules, Swept, Open),
    closes(Rules, Open, Left, Right, _).

%   door_rules(-Rules): the settings of plausible_door/2, read once for a frame's doors:
%   `door_rules(MinWidth, MaxWidth, JambReach, WallAngle)`.
door_rules(door_rules(MinWidth, MaxWidth, Reach, MaxAngle)) :-
    cached_setting(door_min_width, MinWidth),
    cached_setting(door_max_width, MaxWidth),
    cached_setting(door_jamb_reach, Reach),
    cached_setting(door_wall_angle, MaxAngle).

%!  discontinuity_sweep(-Discontinuities) is det.
%
%   Discontinuities are the `r` and `l` landmarks of the current frame, as
%   `discontinuity(Kind, Index, Metres, AngleDeg)`, in the order the laser meets them:
%   by increasing bearing; equal bearings `l` first, then by distance, then by position
%   in the frame, so that the order in which perception listed them never matters.

discontinuity_sweep(Discontinuities) :-
    (   frame_landmarks(Landmarks)
    ->  discontinuities(Landmarks, Unordered)
    ;   Unordered = []
    ),
    predsort(sweep_order, Unordered, Discontinuities).

discontinuities([], []).
discontinuities([landmark(Kind, Index, Metres, AngleDeg, _)|Landmarks], Discontinuities) :-
    (   discontinuity_kind(Kind)
    ->  Discontinuities = [discontinuity(Kind, Index, Metres, AngleDeg)|Discontinuities1]
    ;   Discontinuities = Discontinuities1
    ),
    discontinuities(Landmarks, Discontinuities1).

discontinuity_kind(r).
discontinuity_kind(l).

% Numbers are compared arithmetically (-0.0 and 0.0 are the same bearing); Order is never
% `=`, the positions in the frame being distinct.
sweep_order(Order, discontinuity(Kind1, Index1, Metres1, Angle1),
            discontinuity(Kind2, Index2, Metres2, Angle2)) :-
    (   Angle1 =\= Angle2
    ->  compare_numbers(Order, Angle1, Angle2)
    ;   Kind1 \== Kind2
    ->  compare(Order, Kind1, Kind2)
    ;   Metres1 =\= Metres2
    ->  compare_numbers(Order, Metres1, Metres2)
    ;   compare(Order, Index1, Index2)
    ).

compare_numbers(Order, X, Y) :-
    (   X < Y
    ->  Order = (<)
    ;   Order = (>)
    ).

%   open_candidates(+Rules, +Swept, -Open): after the sweep has met the discontinuities
%   Swept (in order), Open are the right discontinuities still open, the most recent first.

open_candidates(Rules, Swept, Open) :-
    foldl(sweep_step(Rules), Swept, [], Open).

sweep_step(Rules, Discontinuity, Open0, Open) :-
    (   Discontinuity = discontinuity(r, _, _, _)
    ->  Open = [Discontinuity|Open0]
    ;   closes(Rules, Open0, Discontinuity, _, Open1)
    ->  Open = Open1
    ;   Open = Open0
    ).

%   closes(+Rules, +Open, +Left, -Right, -Rest): Left closes Right, the first of the open
%   candidates Open that makes a plausible door with it; Rest are the candidates opened
%   before Right, still open after Left.

closes(Rules, [Candidate|Open0], Left, Right, Open) :-
    (   plausible_door(Rules, Candidate, Left)
    ->  Right = Candidate,
        Open = Open0
    ;   closes(Rules, Open0, Left, Right, Open)
    ).

%   sweep_doors(+Discontinuities, +Rules, +Open, -Pairs): every Right-Left of door/2, in
%   the order of their Left, in one pass of the sweep of open_candidates/3 that records
%   each door it closes (door/2 sweeps again for each Left).

sweep_doors([], _, _, []).
sweep_doors([Discontinuity|Discontinuities], Rules, Open0, Pairs) :-
    (   Discontinuity = discontinuity(r, _, _, _)
    ->  sweep_doors(Discontinuities, Rules, [Discontinuity|Open0], Pairs)
    ;   closes(Rules, Open0, Discontinuity, Right, Open)
    ->  Pairs = [Right-Discontinuity|Pairs1],
        sweep_doors(Discontinuities, Rules, Open, Pairs1)
    ;   sweep_doors(Discontinuities, Rules, Open0, Pairs)
    ).

%!  plausible_door(+Right, +Left) is semidet.
%
%   Right and Left could be the jambs of a door: the gap between their points (law of
%   cosines) is between the settings `door_min_width` (0.5 m, the robot's diameter) and
%   `door_max_width` (1.4 m), bounds included, and the door is a gap in a wall: at each
%   jamb, either no wall segment of the frame ends there (within `door_jamb_reach`,
%   0.15 m), or one that ends there runs along the line between the jambs (within
%   `door_wall_angle`, 25 degrees).  Without the width check every gap between two pieces
%   of furniture and every corridor mouth would be a door; without the wall check, the
%   gap between a jamb and the corner of a table, whose side meets the door line square.
%   A frame without wall segments is not checked against walls.

plausible_door(Right, Left) :-
    door_rules(Rules),
    plausible_door(Rules, Right, Left).

plausible_door(door_rules(MinWidth, MaxWidth, Reach, MaxAngle), Right, Left) :-
    door_width(Right, Left, Width),
    Width >= MinWidth,
    Width =< MaxWidth,
    jamb_point(Right, RightJamb),
    jamb_point(Left, LeftJamb),
    Line = line(RightJamb, LeftJamb),
    jamb_in_wall_line(Reach, MaxAngle, RightJamb, Line),
    jamb_in_wall_line(Reach, MaxAngle, LeftJamb, Line).

door_width(discontinuity(_, _, D1, A1), discontinuity(_, _, D2, A2), Width) :-
    Width is sqrt(max(0.0, D1*D1 + D2*D2 - 2*D1*D2*cos((A2-A1)*pi/180))).

jamb_point(discontinuity(_, _, Metres, AngleDeg), point(X, Y)) :-
    X is Metres*cos(AngleDeg*pi/180),
    Y is Metres*sin(AngleDeg*pi/180).

jamb_in_wall_line(Reach, MaxAngle, Jamb, Line) :-
    (   wall_ending_at(Reach, Jamb, _)
    ->  once(( wall_ending_at(Reach, Jamb, Wall),
               runs_along(MaxAngle, Wall, Line)
             ))
    ;   true
    ).

wall_ending_at(Reach, point(X, Y), line(point(X1, Y1), point(X2, Y2))) :-
    frame_wall_segment(_, X1, Y1, X2, Y2),
    Gap is min(sqrt((X1-X)*(X1-X) + (Y1-Y)*(Y1-Y)), sqrt((X2-X)*(X2-X) + (Y2-Y)*(Y2-Y))),
    Gap =< Reach.

% The acute angle between the two lines is at most `door_wall_angle` degrees.
runs_along(MaxAngle, Wall, Line) :-
    line_vector(Wall, UX, UY),
    line_vector(Line, VX, VY),
    Angle is atan2(abs(UX*VY - UY*VX), abs(UX*VX + UY*VY)) * 180/pi,
    Angle =< MaxAngle.

line_vector(line(point(X1, Y1), point(X2, Y2)), DX, DY) :-
    DX is X2 - X1,
    DY is Y2 - Y1.

%!  doors_detected(-Doors) is semidet.
%
%   Doors lists `[Orientation, Distance, AngleDeg, Metres]` for every door/2 of the
%   current frame, in the order the sweep meets their right discontinuities: AngleDeg and
%   Metres are the means of its two discontinuities'.  Fails when no frame is set.

doors_detected(Doors) :-
    frame_loaded,
    door_rules(Rules),
    discontinuity_sweep(Discontinuities),
    sweep_doors(Discontinuities, Rules, [], Pairs),
    predsort(by_right_discontinuity, Pairs, Sorted),
    maplist(door_element, Sorted, Doors).

by_right_discontinuity(Order, Right1-_, Right2-_) :-
    sweep_order(Order, Right1, Right2).

door_element(discontinuity(_, _, D1, A1)-discontinuity(_, _, D2, A2), Element) :-
    Angle is (A1+A2)/2,
    Dist is (D1+D2)/2,
    point_description(Angle, Dist, Element).

%!  walls_detected(-Walls) is semidet.
%
%   Walls lists `[Orientation, Distance, Length, AngleDeg, Metres]` for every wall
%   landmark (`w`) of the current frame that is at least 0.15 m long.  Fails when no
%   frame is set.

walls_detected(Walls) :-
    frame_landmarks(Landmarks),
    wall_elements(Landmarks, Walls).

%   One pass over the frame's landmarks (frame_landmark/5 in order), keeping the walls.
wall_elements([], []).
wall_elements([landmark(Kind, _, Dist, Angle, WallLength)|Landmarks], Walls) :-
    (   Kind == w,
        wall_length(WallLength, Length)
    ->  point_description(Angle, Dist, [Orientation, Distance, AngleDeg, Metres]),
        Walls = [[Orientation, Distance, Length, AngleDeg, Metres]|Walls1]
    ;   Walls = Walls1
    ),
    wall_elements(Landmarks, Walls1).

%!  corners_detected(-Corners) is semidet.
%
%   Corners lists `[Orientation, Distance, AngleDeg, Metres]` for every corner
%   landmark (`c`) of the current frame.  Fails when no frame is set.

corners_detected(Corners) :-
    frame_landmarks(Landmarks),
    kind_elements(Landmarks, c, Corners).

%!  obstacles_detected(-Obstacles) is semidet.
%
%   Obstacles lists `[Orientation, Distance, AngleDeg, Metres]` for every obstacle
%   landmark (`o`, a sonar echo) of the current frame.  Fails when no frame is set.

obstacles_detected(Obstacles) :-
    frame_landmarks(Landmarks),
    kind_elements(Landmarks, o, Obstacles).

%   One pass over the frame's landmarks (frame_landmark/5 in order), keeping those of Kind.
kind_elements([], _, []).
kind_elements([landmark(Kind0, _, Dist, Angle, _)|Landmarks], Kind, Elements) :-
    (   Kind0 == Kind
    ->  point_description(Angle, Dist, Element),
        Elements = [Element|Elements1]
    ;   Elements = Elements1
    ),
    kind_elements(Landmarks, Kind, Elements1).


%!  goal_polar(-AngleDeg, -Distance) is semidet.
%
%   The goal of the current frame is at bearing AngleDeg (degrees, in (-180, 180],
%   counter-clockwise positive) and Distance metres from the robot, computed from the
%   robot's pose and the goal point.

goal_polar(AngleDeg, Distance) :-
    frame_robot_pose(X, Y, Theta),
    frame_goal(GX, GY),
    DX is GX - X,
    DY is GY - Y,
    Distance is sqrt(DX*DX + DY*DY),
    Bearing is (atan2(DY, DX) - Theta) * (180/pi),
    wrap_degrees(Bearing, AngleDeg).

%!  goal_position(-GoalPosition) is semidet.
%
%   GoalPosition is `[Orientation, Distance]`, the discretized goal_polar/2.

goal_position([Orientation, Distance]) :-
    goal_polar(AngleDeg, Metres),
    orientation(AngleDeg, Orientation),
    distance_description(Metres, Distance).

%!  goal_reached(?Reached) is semidet.
%
%   Reached is `true` if the goal is within the setting `goal_reached_radius` (0.5 m,
%   bound included) of the robot, `false` otherwise.

goal_reached(Reached) :-
    goal_polar(_, Metres),
    cached_setting(goal_reached_radius, Radius),
    (   Metres =< Radius
    ->  Reached = true
    ;   Reached = false
    ).

%!  go(?Go, -Speed) is semidet.
%
%   Go describes the odometer's speed of the current frame (`front`, `nil` or `back`, see
%   go_description/2) and Speed is that speed (m/s) rounded to two decimals.

go(Go, Speed) :-
    frame_odometry(Speed0, _),
    go_description(Speed0, Go),
    round_value(Speed0, Speed).

%!  turn(?Turn, -AngleDeg) is semidet.
%
%   Turn describes the odometer's heading change of the current frame (see
%   turn_description/2) and AngleDeg is that change (degrees, counter-clockwise positive)
%   rounded to two decimals.

turn(Turn, AngleDeg) :-
    frame_odometry(_, AngleDeg0),
    turn_description(AngleDeg0, Turn),
    round_value(AngleDeg0, AngleDeg).

%!  rstate(-RState) is semidet.
%
%   RState is the r-state of the current frame, the conjunction
%   `(place(P), doors_detected(Ds), walls_detected(Ws), corners_detected(Cs),
%   obstacles_detected(Os), goal_position(G), goal_reached(R))`.  Fails when no frame
%   is set.

rstate(RState) :-
    rstate_term(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached),
    place(Place),
    doors_detected(Doors),
    walls_detected(Walls),
    corners_detected(Corners),
    obstacles_detected(Obstacles),
    goal_position(Goal),
    goal_reached(Reached).

%!  rstate_term(?RState, ?Place, ?Doors, ?Walls, ?Corners, ?Obstacles, ?Goal, ?Reached)
%!      is semidet.
%
%   RState is the r-state term of the seven parts, in the order of rstate/1: the one
%   place that spells the term out.  The parts are not checked (rstate_parts/8 checks them).

rstate_term(( place(Place),
              doors_detected(Doors),
              walls_detected(Walls),
              corners_detected(Corners),
              obstacles_detected(Obstacles),
              goal_position(Goal),
              goal_reached(Reached)
            ),
            Place, Doors, Walls, Corners, Obstacles, Goal, Reached).

%!  raction(-RAction) is semidet.
%
%   RAction is the r-action of the current frame, `(go(Go, Speed), turn(Turn, AngleDeg))`.

raction((go(Go, Speed), turn(Turn, AngleDeg))) :-
    go(Go, Speed),
    turn(Turn, AngleDeg).

%!  rstate_key(+RState, -Key) is det.
%
%   rstate_key/3 on the elements of the setting `key_elements` (key_elements/1): the key
%   of an interactive session (the console).  Code that holds a DB or a policy passes the
%   key it was built with to rstate_key/3 instead.
%
%   @error domain_error(rstate, RState) if RState is not an r-state.

rstate_key(RState, Key) :-
    key_elements(Kinds),
    rstate_key(Kinds, RState, Key).

%!  rstate_key(+Kinds, +RState, -Key) is det.
%
%   Key is the canonical description of RState: the same conjunction with only the
%   nominal values of each element (`[Orientation, Distance]`, for walls
%   `[Orientation, Distance, Length]`), each list sorted in the standard order of terms
%   with duplicates kept.  Only the elements that Kinds (a list of key_element_spec/3
%   specifications, e.g. `[doors, 'walls@hit', 'obstacles@hit']`) name are kept: the lists
%   of the kinds it leaves out are empty in the key.  Two r-states are the same r-state
%   iff their keys on the same Kinds are ==.
%
%   @error type_error(list, Kinds) if Kinds is not a list.
%   @error domain_error(rstate, RState) if RState is not an r-state.

rstate_key(Kinds, RState, Key) :-
    key_ranks(Kinds, ranks(DoorRules, WallRules, CornerRules, ObstacleRules)),
    rstate_parts(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached),
    key_multiset(DoorRules, Doors, 2, DoorKeys),
    key_multiset(WallRules, Walls, 3, WallKeys),
    key_multiset(CornerRules, Corners, 2, CornerKeys),
    key_multiset(ObstacleRules, Obstacles, 2, ObstacleKeys),
    rstate_term(Key, Place, DoorKeys, WallKeys, CornerKeys, ObstacleKeys, Goal, Reached).

%   key_ranks(+Kinds, -Ranks): for each element kind, in the order of rstate/1, the rules
%   by which Kinds keep its elements, or `none`: a list of Rank-Orientations, an element
%   kept when its distance class has at most that rank (distance_rank/2) and its
%   orientation is one of Orientations (`any`: every orientation); worked out once per
%   list of Kinds (a process meets a few).
:- dynamic key_ranks_known/2.                    % Kinds, Ranks

key_ranks(Kinds, Ranks) :-
    (   key_ranks_known(Kinds0, Ranks0),
        Kinds0 == Kinds
    ->  Ranks = Ranks0
    ;   must_be(list, Kinds),
        maplist(kind_rank(Kinds), [doors, walls, corners, obstacles], [D, W, C, O]),
        Ranks = ranks(D, W, C, O),
        (   ground(Kinds)
        ->  assertz(key_ranks_known(Kinds, Ranks))
        ;   true
        )
    ).

kind_rank(Kinds, Kind, Rules) :-
    findall(Rank-Orientations,
            ( member(Spec, Kinds),
              key_element_spec(Spec, Kind, Limit, Orientations),
              distance_rank(Limit, Rank)
            ),
            Rules0),
    (   Rules0 == []
    ->  Rules = none
    ;   sort(Rules0, Rules)
    ).

%!  key_elements(-Kinds) is det.
%
%   Kinds is the setting `key_elements`: the r-state key of rstate_key/2.

key_elements(Kinds) :-
    setting(key_elements, Kinds).

%!  checked_key_elements(+Kinds0, -Kinds) is det.
%
%   Kinds is the list Kinds0 of key specifications (key_element_spec/3), atoms or strings,
%   as atoms.
%
%   @error type_error(list, Kinds0) if Kinds0 is not a list.
%   @error domain_error(key_element_spec, Spec) for an entry that is not a specification.

checked_key_elements(Kinds0, Kinds) :-
    must_be(list, Kinds0),
    maplist(key_spec_atom, Kinds0, Kinds).

key_spec_atom(Spec0, Spec) :-
    (   ( atom(Spec0) ; string(Spec0) ),
        atom_string(Spec, Spec0),
        key_element_spec(Spec, _, _)
    ->  true
    ;   domain_error(key_element_spec, Spec0)
    ).

key_multiset(none, _, _, []) :-
    !.
key_multiset(Rules, Elements, Arity, Multiset) :-
    kept_nominals(Elements, Rules, Arity, Nominals),
    msort(Nominals, Multiset).

%   The nominal prefixes (of Arity values) of the elements some rule of Rules keeps.
kept_nominals([], _, _, []).
kept_nominals([Element|Elements], Rules, Arity, Nominals) :-
    Element = [Orientation, Distance|_],
    distance_rank(Distance, ElementRank),
    (   kept_by(Rules, ElementRank, Orientation)
    ->  nominal_prefix(Arity, Element, Nominal),
        Nominals = [Nominal|Nominals1]
    ;   Nominals = Nominals1
    ),
    kept_nominals(Elements, Rules, Arity, Nominals1).

kept_by([Rank-Orientations|Rules], ElementRank, Orientation) :-
    (   ElementRank =< Rank,
        (   Orientations == any
        ->  true
        ;   memberchk(Orientation, Orientations)
        )
    ->  true
    ;   kept_by(Rules, ElementRank, Orientation)
    ).

%!  key_element_spec(?Spec, ?Kind, ?Limit) is nondet.
%
%   Spec is an entry of the setting `key_elements`: the atom Kind (a kind of element:
%   `doors`, `walls`, `corners` or `obstacles`; Limit is then `far`, every element), the
%   atom `'Kind@Limit'` with Limit a distance class (`hit`, `close`, `near`, `far`): the
%   elements of Kind at Limit or closer, or `'Kind@Limit:Orientations'`, the same only in
%   the orientations named (key_element_spec/4).
%
%   ```
%   ?- key_element_spec('walls@hit', Kind, Limit).
%   Kind = walls, Limit = hit.
%   ```

key_element_spec(Spec, Kind, Limit) :-
    atom(Spec),
    !,
    key_element_spec(Spec, Kind, Limit, _).
key_element_spec(Spec, Kind, Limit) :-
    element_kind(Kind),
    distance_name(Limit),
    (   Limit == far
    ->  Spec = Kind
    ;   atomic_list_concat([Kind, Limit], @, Spec)
    ).

%!  key_element_spec(+Spec, -Kind, -Limit, -Orientations) is semidet.
%
%   Spec as in key_element_spec/3, with Orientations `any`, or the list of the
%   orientations that Spec's `:` suffix names, separated by `+`: `'walls@close:front'` keeps
%   the walls in front of the robot within 1.5 m (the one it is driving into before it
%   touches it), `'walls@close:front+left-front'` those and the ones to its front left.
%
%   ```
%   ?- key_element_spec('walls@close:front', Kind, Limit, Orientations).
%   Kind = walls, Limit = close, Orientations = [front].
%   ```

key_element_spec(Spec, Kind, Limit, Orientations) :-
    atom(Spec),
    (   atomic_list_concat([Kind, Rest], @, Spec)
    ->  element_kind(Kind),
        (   atomic_list_concat([Limit, Named], :, Rest)
        ->  atomic_list_concat(Orientations0, +, Named),
            Orientations0 \== [''],
            maplist(orientation_name, Orientations0),
            sort(Orientations0, Orientations)
        ;   Limit = Rest,
            Orientations = any
        ),
        distance_name(Limit)
    ;   element_kind(Spec)
    ->  Kind = Spec,
        Limit = far,
        Orientations = any
    ).

element_kind(doors).
element_kind(walls).
element_kind(corners).
element_kind(obstacles).

distance_rank(hit, 0).
distance_rank(close, 1).
distance_rank(near, 2).
distance_rank(far, 3).

rstate_parts(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached) :-
    must_be(ground, RState),
    (   rstate_term(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached),
        place_name(Place),
        elements(Doors, point),
        elements(Walls, wall),
        elements(Corners, point),
        elements(Obstacles, point),
        Goal = [GoalOrientation, GoalDistance],
        orientation_name(GoalOrientation),
        distance_name(GoalDistance),
        reached_name(Reached)
    ->  true
    ;   domain_error(rstate, RState)
    ).

elements([], _).
elements([Element|Elements], Shape) :-
    element(Shape, Element),
    elements(Elements, Shape).

element(point, [Orientation, Distance, AngleDeg, Metres]) :-
    orientation_name(Orientation),
    distance_name(Distance),
    number(AngleDeg),
    number(Metres).
element(wall, [Orientation, Distance, Length, AngleDeg, Metres]) :-
    orientation_name(Orientation),
    distance_name(Distance),
    wall_length_name(Length),
    number(AngleDeg),
    number(Metres).

reached_name(true).
reached_name(false).

nominal_prefix(2, [Orientation, Distance|_], [Orientation, Distance]).
nominal_prefix(3, [Orientation, Distance, Length|_], [Orientation, Distance, Length]).

%!  rstate_key_hash(+Key, -Hash) is det.
%
%   Hash is term_hash/2 of Key: the integer on which the trace DB indexes its registers.
%   Different keys may share a hash; compare keys with ==/2.
%
%   @error instantiation_error if Key is not ground.

rstate_key_hash(Key, Hash) :-
    must_be(ground, Key),
    term_hash(Key, Hash).

%!  raction_key(+RAction, -Key) is det.
%
%   Key is the nominal description `(go(Go), turn(Turn))` of RAction.
%
%   @error domain_error(raction, RAction) if RAction is not an r-action.

raction_key(RAction, (go(Go), turn(Turn))) :-
    must_be(ground, RAction),
    (   RAction = (go(Go, Speed), turn(Turn, AngleDeg)),
        go_name(Go),
        number(Speed),
        turn_name(Turn),
        number(AngleDeg)
    ->  true
    ;   domain_error(raction, RAction)
    ).

%!  rstate_canonical(+RState0, -RState) is det.
%
%   RState is RState0 with each element list sorted in the standard order of terms
%   (nominal values first, then bearing and distance), so that registers of the same
%   r-state list their elements in corresponding order.
%
%   @error domain_error(rstate, RState0) if RState0 is not an r-state.

rstate_canonical(RState0, RState) :-
    rstate_parts(RState0, Place, Doors0, Walls0, Corners0, Obstacles0, Goal, Reached),
    msort(Doors0, Doors),
    msort(Walls0, Walls),
    msort(Corners0, Corners),
    msort(Obstacles0, Obstacles),
    rstate_term(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached).

%!  same_rstate(+RState1, +RState2) is semidet.
%
%   True if RState1 and RState2 are the same r-state: their keys (rstate_key/2) are
%   identical.

same_rstate(RState1, RState2) :-
    rstate_key(RState1, Key1),
    rstate_key(RState2, Key2),
    Key1 == Key2.
