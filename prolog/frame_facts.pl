:- module(frame_facts,
          [ set_frame/1,                % +Frame
            clear_frame/0,
            frame_loaded/0,
            frame_landmark/5,           % ?Kind, ?Index, ?Distance, ?AngleDeg, ?Attribute
            frame_landmarks/1,          % -Landmarks
            frame_place/1,              % ?Place
            frame_robot_pose/3,         % ?X, ?Y, ?Theta
            frame_goal/2,               % ?X, ?Y
            frame_odometry/2,           % ?Speed, ?TurnDeg
            frame_wall_segment/5,       % ?Index, ?X1, ?Y1, ?X2, ?Y2
            place_name/1,               % ?Place
            landmark_kind/1             % ?Kind
          ]).
% Arithmetic compiled to virtual-machine instructions in this file (the flag is scoped to
% the file): the same functions on the same numbers, without a call to is/2 and the
% comparisons each (they are most of a frame's r-state).
:- set_prolog_flag(optimise, true).
:- use_module(library(error), [must_be/2, domain_error/2]).
:- use_module(library(lists), [member/2]).
:- use_module(library(apply), [maplist/2]).

/** <module> The facts of the current frame

One frame of a trace, after perception (Section 3 of the paper), is a set of natural
landmarks, the robot's place, the robot's pose, the goal and the odometer reading, and
optionally the wall segments perception fitted.
set_frame/1 replaces the facts of the current frame by those of a new one; the r-state
predicates (module `rstate`) are relations over these facts.

A frame is the term

```
frame(Landmarks, Place, robot(X, Y, Theta), goal(GX, GY), odometry(Speed, TurnDeg))
frame(Landmarks, Place, robot(X, Y, Theta), goal(GX, GY), odometry(Speed, TurnDeg), Walls)
```

  - Landmarks: a list of `landmark(Distance, AngleDeg, Attribute, Kind)`, the paper's
    tuple (DL, thetaL, A, T): Distance in metres (>= 0), AngleDeg the bearing in degrees
    (counter-clockwise positive), Attribute the depth of a discontinuity or the length of
    a wall (m, 0.0 otherwise) and Kind one of `r`, `l`, `w`, `c`, `o`.
  - Place: `'in-room'`, `'in-door'`, `'in-corridor'` or `'in-intersection'`.
  - X, Y (m) and Theta (rad, counter-clockwise from the map's x axis): the robot's pose.
  - GX, GY (m): the goal point in the same map frame.
  - Speed (m/s) and TurnDeg (degrees, counter-clockwise positive): the odometer's mean
    forward speed and heading change over the last control step.
  - Walls (optional, `[]` in a frame/5): a list of `wall_segment(X1, Y1, X2, Y2)`, the end
    points (m) of the wall segments perception fitted, in the robot frame (x ahead, y to
    the left).  The `w` landmarks give a wall's nearest point and length but not its
    direction; the door relation (module `rstate`) uses these to check that a door's jambs
    are in line with the walls that end at them.

The facts are thread-local: each Prolog thread (and each janus engine) has its own current
frame.  They are held as one term in a global variable of the thread (nb_setval/2), which
set_frame/1 replaces in one step and the accessors read without copying it.

```
?- set_frame(frame([landmark(0.92, -17.6, 4.8, r)], 'in-room',
                   robot(0.0, 0.0, 0.0), goal(5.0, -3.0), odometry(0.0, -92.0))),
   frame_landmark(Kind, I, D, A, Att).
Kind = r, I = 1, D = 0.92, A = -17.6, Att = 4.8.
```
*/

%   The current frame of the thread: `frame(Landmarks, Walls, Place, X, Y, Theta, GX, GY,
%   Speed, TurnDeg)`, Landmarks a list of `landmark(Kind, Index, Distance, AngleDeg,
%   Attribute)` and Walls of `wall_segment(Index, X1, Y1, X2, Y2)`, both in frame order;
%   the atom `none` (or no value) when no frame is set.
frame_key(tsrrlca_frame).

%!  set_frame(+Frame) is det.
%
%   Make Frame (see the module header) the current frame, replacing the previous one.
%   Frame is checked completely before anything is changed.
%
%   @error type_error(Type, Value) or domain_error(Domain, Value) for a malformed frame.

set_frame(Frame) :-
    must_be(compound, Frame),
    (   frame_parts(Frame, Landmarks, Place, Robot, Goal, Odometry, Walls)
    ->  true
    ;   domain_error(frame, Frame)
    ),
    must_be(list, Landmarks),
    must_be(list, Walls),
    numbered_landmarks(Landmarks, 1, Numbered),     % each checked (check_landmark/1)
    numbered_walls(Walls, 1, NumberedWalls),        % each checked (check_wall_segment/1)
    check_place(Place),
    check_robot(Robot),
    check_goal(Goal),
    check_odometry(Odometry),
    Robot = robot(X, Y, Theta),
    Goal = goal(GX, GY),
    Odometry = odometry(Speed, TurnDeg),
    frame_key(Key),
    nb_setval(Key, frame(Numbered, NumberedWalls, Place, X, Y, Theta, GX, GY, Speed,
                         TurnDeg)).

frame_parts(frame(Landmarks, Place, Robot, Goal, Odometry),
            Landmarks, Place, Robot, Goal, Odometry, []).
frame_parts(frame(Landmarks, Place, Robot, Goal, Odometry, Walls),
            Landmarks, Place, Robot, Goal, Odometry, Walls).

check_landmark(Landmark) :-
    (   Landmark = landmark(Distance, AngleDeg, Attribute, Kind),
        number(Distance),
        Distance >= 0,
        number(AngleDeg),
        number(Attribute),
        atom(Kind),
        landmark_kind(Kind)
    ->  true                            % the common case, checked without must_be/2
    ;   Landmark = landmark(Distance, AngleDeg, Attribute, Kind)
    ->  check_distance(Distance),
        must_be(number, AngleDeg),
        must_be(number, Attribute),
        check_kind(Kind)
    ;   domain_error(landmark, Landmark)
    ).

check_wall_segment(Wall) :-
    check_numbers(wall_segment(_, _, _, _), wall_segment, Wall).

check_distance(Distance) :-
    must_be(number, Distance),
    (   Distance >= 0
    ->  true
    ;   domain_error(non_negative_distance, Distance)
    ).

check_kind(Kind) :-
    must_be(atom, Kind),
    (   landmark_kind(Kind)
    ->  true
    ;   domain_error(landmark_kind, Kind)
    ).

%   Each check tests the common case first and leaves the precise error to must_be/2.
check_place(Place) :-
    (   atom(Place),
        place_name(Place)
    ->  true
    ;   must_be(atom, Place),
        domain_error(place, Place)
    ).

check_robot(Robot) :-
    check_numbers(robot(_, _, _), robot_pose, Robot).

check_goal(Goal) :-
    check_numbers(goal(_, _), goal, Goal).

check_odometry(Odometry) :-
    check_numbers(odometry(_, _), odometry, Odometry).

%   check_numbers(+Shape, +Name, +Term): Term unifies with Shape, a compound of fresh
%   arguments, and every argument is a number; else the error of must_be(number, _) on
%   the first one that is not, or domain_error(Name, Term) when Term is not of Shape.
check_numbers(Shape, Name, Term) :-
    (   Term = Shape
    ->  Shape =.. [_|Arguments],
        (   numbers(Arguments)
        ->  true
        ;   maplist(must_be(number), Arguments)
        )
    ;   domain_error(Name, Term)
    ).

numbers([]).
numbers([X|Xs]) :-
    number(X),
    numbers(Xs).

numbered_landmarks([], _, []).
numbered_landmarks([Landmark|Landmarks], Index,
                   [landmark(Kind, Index, Distance, AngleDeg, Attribute)|Numbered]) :-
    check_landmark(Landmark),
    Landmark = landmark(Distance, AngleDeg, Attribute, Kind),
    Next is Index + 1,
    numbered_landmarks(Landmarks, Next, Numbered).

numbered_walls([], _, []).
numbered_walls([Wall|Walls], Index, [wall_segment(Index, X1, Y1, X2, Y2)|Numbered]) :-
    check_wall_segment(Wall),
    Wall = wall_segment(X1, Y1, X2, Y2),
    Next is Index + 1,
    numbered_walls(Walls, Next, Numbered).

%!  clear_frame is det.
%
%   Remove the facts of the current frame.

clear_frame :-
    frame_key(Key),
    nb_setval(Key, none).

%   current_frame(-Frame) is semidet: the thread's current frame term (not copied).
current_frame(Frame) :-
    frame_key(Key),
    nb_current(Key, Frame),
    Frame \== none.

%!  frame_loaded is semidet.
%
%   True if a current frame has been set (and not cleared).

frame_loaded :-
    current_frame(_).

%!  frame_landmark(?Kind, ?Index, ?Distance, ?AngleDeg, ?Attribute) is nondet.
%
%   The Index-th landmark of the current frame (1-based, in the order given to
%   set_frame/1) is of kind Kind at Distance metres and AngleDeg degrees, with the
%   distinctive attribute Attribute.  Enumerates the landmarks in that order.

frame_landmark(Kind, Index, Distance, AngleDeg, Attribute) :-
    current_frame(frame(Landmarks, _, _, _, _, _, _, _, _, _)),
    member(landmark(Kind, Index, Distance, AngleDeg, Attribute), Landmarks).

%!  frame_landmarks(-Landmarks) is semidet.
%
%   Landmarks lists `landmark(Kind, Index, Distance, AngleDeg, Attribute)` for every
%   frame_landmark/5 of the current frame, in their order: for one pass over all of them.
%   Fails when no frame is set.

frame_landmarks(Landmarks) :-
    current_frame(frame(Landmarks, _, _, _, _, _, _, _, _, _)).

%!  frame_place(?Place) is semidet.
%
%   Place is the robot's place in the current frame.

frame_place(Place) :-
    current_frame(frame(_, _, Place, _, _, _, _, _, _, _)).

%!  frame_robot_pose(?X, ?Y, ?Theta) is semidet.
%
%   The robot's pose in the current frame: metres and radians, map frame.

frame_robot_pose(X, Y, Theta) :-
    current_frame(frame(_, _, _, X, Y, Theta, _, _, _, _)).

%!  frame_goal(?X, ?Y) is semidet.
%
%   The goal point (m, map frame) of the current frame.

frame_goal(X, Y) :-
    current_frame(frame(_, _, _, _, _, _, X, Y, _, _)).

%!  frame_odometry(?Speed, ?TurnDeg) is semidet.
%
%   The odometer of the current frame: mean speed (m/s) and heading change (degrees,
%   counter-clockwise positive) over the last control step.

frame_odometry(Speed, TurnDeg) :-
    current_frame(frame(_, _, _, _, _, _, _, _, Speed, TurnDeg)).

%!  frame_wall_segment(?Index, ?X1, ?Y1, ?X2, ?Y2) is nondet.
%
%   The Index-th wall segment of the current frame (1-based) runs from (X1, Y1) to
%   (X2, Y2), metres in the robot frame.  A frame set without wall segments has none.

frame_wall_segment(Index, X1, Y1, X2, Y2) :-
    current_frame(frame(_, Walls, _, _, _, _, _, _, _, _)),
    member(wall_segment(Index, X1, Y1, X2, Y2), Walls).

%!  place_name(?Place) is nondet.
%
%   Place is one of the paper's places.

place_name('in-room').
place_name('in-door').
place_name('in-corridor').
place_name('in-intersection').

%!  landmark_kind(?Kind) is nondet.
%
%   Kind is the type T of a natural landmark: `r` and `l` right and left discontinuity,
%   `w` wall, `c` corner, `o` obstacle.

landmark_kind(r).
landmark_kind(l).
landmark_kind(w).
landmark_kind(c).
landmark_kind(o).
