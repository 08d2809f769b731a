:- module(rstate,
          [ place/1,                    % ?Place
            door/2,                     % ?Right, ?Left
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
            raction/1,                  % -RAction
            rstate_key/2,               % +RState, -Key
            rstate_key_hash/2,          % +Key, -Hash
            raction_key/2,              % +RAction, -Key
            rstate_canonical/2,         % +RState0, -RState
            same_rstate/2               % +RState1, +RState2
          ]).
:- use_module(library(error), [must_be/2, domain_error/2]).
:- use_module(library(lists), [nextto/3, memberchk/2]).
:- use_module(library(apply), [maplist/3]).
:- use_module(library(pairs), [pairs_values/2]).
:- use_module(library(settings), [setting/4, setting/2]).
:- use_module(frame_facts,
              [ frame_loaded/0,
                frame_landmark/5,
                frame_place/1,
                frame_robot_pose/3,
                frame_goal/2,
                frame_odometry/2,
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

Which element predicates enter the key is the setting `key_elements`.  By default only the
doors do: place, doors, goal position and goal reached decide the r-state, while walls,
corners and obstacles are still described in every r-state (with their numeric values, for
the triangulation of stage 2) but do not split it.  With all four kinds, nearly every pose
of a map is an r-state of its own (4,758 distinct over 5,000 random poses of Map 1, against
the paper's 655), no r-state recurs between buildings, and neither learning nor transfer is
possible; `docs/relational.md` gives the measurements behind the default.
*/

:- setting(key_elements, list(oneof([doors, walls, corners, obstacles])), [doors],
           'The element predicates whose nominal descriptions make the r-state key').
:- setting(door_min_width, between(0.0, 100.0), 0.5,
           'Narrowest gap (m) between the discontinuities of a door').
:- setting(door_max_width, between(0.0, 100.0), 1.6,
           'Widest gap (m) between the discontinuities of a door').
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
%   frame, make a door: Right is a right discontinuity (`r`), Left a left one (`l`),
%   Left *follows* Right, i.e. it is the next discontinuity by increasing bearing (the
%   next one the laser meets sweeping from right to left; equal bearings are ordered by
%   kind, `l` before `r`, then by distance, so that the order in which the landmarks were
%   found never matters), and the gap between their points (law of cosines) is between the
%   settings `door_min_width` (0.5 m, the robot's diameter) and `door_max_width` (1.6 m),
%   bounds included.  Without the width check every gap between two pieces of furniture
%   and every corridor mouth would be a door.

door(Right, Left) :-
    followed_by(Right, Left),
    Right = discontinuity(r, _, _, _),
    Left = discontinuity(l, _, _, _),
    door_width(Right, Left, Width),
    setting(door_min_width, MinWidth),
    setting(door_max_width, MaxWidth),
    Width >= MinWidth,
    Width =< MaxWidth.

followed_by(First, Next) :-
    discontinuities_by_bearing(Discontinuities),
    nextto(First, Next, Discontinuities).

discontinuities_by_bearing(Discontinuities) :-
    findall(by(AngleDeg, Kind, Metres, Index)-discontinuity(Kind, Index, Metres, AngleDeg),
            ( frame_landmark(Kind, Index, Metres, AngleDeg, _),
              discontinuity_kind(Kind)
            ),
            Keyed),
    keysort(Keyed, Sorted),
    pairs_values(Sorted, Discontinuities).

discontinuity_kind(r).
discontinuity_kind(l).

door_width(discontinuity(_, _, D1, A1), discontinuity(_, _, D2, A2), Width) :-
    Width is sqrt(max(0.0, D1*D1 + D2*D2 - 2*D1*D2*cos((A2-A1)*pi/180))).

%!  doors_detected(-Doors) is semidet.
%
%   Doors lists `[Orientation, Distance, AngleDeg, Metres]` for every door/2 of the
%   current frame: AngleDeg and Metres are the means of its two discontinuities.  Fails
%   when no frame is set.

doors_detected(Doors) :-
    frame_loaded,
    findall(Door, door_element(Door), Doors).

door_element([Orientation, Distance, AngleDeg, Metres]) :-
    door(discontinuity(_, _, D1, A1), discontinuity(_, _, D2, A2)),
    Angle is (A1+A2)/2,
    Dist is (D1+D2)/2,
    point_description(Angle, Dist, [Orientation, Distance, AngleDeg, Metres]).

%!  walls_detected(-Walls) is semidet.
%
%   Walls lists `[Orientation, Distance, Length, AngleDeg, Metres]` for every wall
%   landmark (`w`) of the current frame that is at least 0.15 m long.  Fails when no
%   frame is set.

walls_detected(Walls) :-
    frame_loaded,
    findall(Wall, wall_element(Wall), Walls).

wall_element([Orientation, Distance, Length, AngleDeg, Metres]) :-
    frame_landmark(w, _, Dist, Angle, WallLength),
    wall_length(WallLength, Length),
    point_description(Angle, Dist, [Orientation, Distance, AngleDeg, Metres]).

%!  corners_detected(-Corners) is semidet.
%
%   Corners lists `[Orientation, Distance, AngleDeg, Metres]` for every corner
%   landmark (`c`) of the current frame.  Fails when no frame is set.

corners_detected(Corners) :-
    frame_loaded,
    findall(Corner, kind_element(c, Corner), Corners).

%!  obstacles_detected(-Obstacles) is semidet.
%
%   Obstacles lists `[Orientation, Distance, AngleDeg, Metres]` for every obstacle
%   landmark (`o`, a sonar echo) of the current frame.  Fails when no frame is set.

obstacles_detected(Obstacles) :-
    frame_loaded,
    findall(Obstacle, kind_element(o, Obstacle), Obstacles).

kind_element(Kind, Element) :-
    frame_landmark(Kind, _, Dist, Angle, _),
    point_description(Angle, Dist, Element).

point_description(Angle, Dist, [Orientation, Distance, AngleDeg, Metres]) :-
    orientation(Angle, Orientation),
    distance_description(Dist, Distance),
    round_value(Angle, AngleDeg),
    round_value(Dist, Metres).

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
    setting(goal_reached_radius, Radius),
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

rstate(( place(Place),
         doors_detected(Doors),
         walls_detected(Walls),
         corners_detected(Corners),
         obstacles_detected(Obstacles),
         goal_position(Goal),
         goal_reached(Reached)
       )) :-
    place(Place),
    doors_detected(Doors),
    walls_detected(Walls),
    corners_detected(Corners),
    obstacles_detected(Obstacles),
    goal_position(Goal),
    goal_reached(Reached).

%!  raction(-RAction) is semidet.
%
%   RAction is the r-action of the current frame, `(go(Go, Speed), turn(Turn, AngleDeg))`.

raction((go(Go, Speed), turn(Turn, AngleDeg))) :-
    go(Go, Speed),
    turn(Turn, AngleDeg).

%!  rstate_key(+RState, -Key) is det.
%
%   Key is the canonical description of RState: the same conjunction with only the
%   nominal values of each element (`[Orientation, Distance]`, for walls
%   `[Orientation, Distance, Length]`), each list sorted in the standard order of terms
%   with duplicates kept.  The lists of the element kinds left out of the setting
%   `key_elements` are empty in the key.  Two r-states are the same r-state iff their keys
%   are ==.
%
%   @error domain_error(rstate, RState) if RState is not an r-state.

rstate_key(RState, Key) :-
    rstate_parts(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached),
    setting(key_elements, Kinds),
    key_multiset(doors, Kinds, Doors, 2, DoorKeys),
    key_multiset(walls, Kinds, Walls, 3, WallKeys),
    key_multiset(corners, Kinds, Corners, 2, CornerKeys),
    key_multiset(obstacles, Kinds, Obstacles, 2, ObstacleKeys),
    Key = ( place(Place),
            doors_detected(DoorKeys),
            walls_detected(WallKeys),
            corners_detected(CornerKeys),
            obstacles_detected(ObstacleKeys),
            goal_position(Goal),
            goal_reached(Reached)
          ).

key_multiset(Kind, Kinds, Elements, Arity, Multiset) :-
    (   memberchk(Kind, Kinds)
    ->  nominal_multiset(Elements, Arity, Multiset)
    ;   Multiset = []
    ).

rstate_parts(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached) :-
    must_be(ground, RState),
    (   RState = ( place(Place),
                   doors_detected(Doors),
                   walls_detected(Walls),
                   corners_detected(Corners),
                   obstacles_detected(Obstacles),
                   goal_position(Goal),
                   goal_reached(Reached)
                 ),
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

nominal_multiset(Elements, Arity, Multiset) :-
    maplist(nominal_prefix(Arity), Elements, Nominals),
    msort(Nominals, Multiset).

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
    RState = ( place(Place),
               doors_detected(Doors),
               walls_detected(Walls),
               corners_detected(Corners),
               obstacles_detected(Obstacles),
               goal_position(Goal),
               goal_reached(Reached)
             ).

%!  same_rstate(+RState1, +RState2) is semidet.
%
%   True if RState1 and RState2 are the same r-state: their keys are identical.

same_rstate(RState1, RState2) :-
    rstate_key(RState1, Key1),
    rstate_key(RState2, Key2),
    Key1 == Key2.
