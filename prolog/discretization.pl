:- module(discretization,
          [ orientation/2,              % +AngleDeg, -Orientation
            distance_description/2,     % +Metres, -Description
            wall_length/2,              % +Metres, -Length
            go_description/2,           % +Speed, -Go
            turn_description/2,         % +AngleDeg, -Turn
            wrap_degrees/2,             % +AngleDeg0, -AngleDeg
            round_value/2,              % +Number, -Rounded
            point_description/3,        % +AngleDeg, +Metres, -Description
            orientation_name/1,         % ?Orientation
            distance_name/1,            % ?Description
            wall_length_name/1,         % ?Length
            go_name/1,                  % ?Go
            turn_name/1                 % ?Turn
          ]).
% Arithmetic compiled to virtual-machine instructions in this file (the flag is scoped to
% the file): the same functions on the same numbers, without a call to is/2 and the
% comparisons each (they are most of a frame's r-state).
:- set_prolog_flag(optimise, true).
:- use_module(library(error), [must_be/2]).
:- use_module(library(settings), [setting/4, setting/2]).
:- use_module(setting_cache, [cached_setting/2]).

/** <module> The paper's discretization of angles, distances, lengths and odometry

Section 4 of Zaragoza & Morales (2010) turns the numbers of a natural landmark and of the
odometer into nominal descriptions.  This module holds those tables and nothing else, so
that every predicate that describes a frame discretizes the same way.

Angles are degrees in the robot frame, counter-clockwise (left) positive, 0 straight ahead.
Boundary conventions (the paper leaves them open):

  - an orientation boundary belongs to the sector nearer straight ahead, so the table is
    symmetric left/right: 22.5 is `front`, -22.5 is `front`, 67.5 is `'left-front'`,
    157.5 is `'left-back'`, 157.6 is `back`;
  - a distance or length boundary belongs to the shorter class: 0.3 m is `hit`, 1.5 m is
    `close`, 4.0 m is `near`; a wall of 1.5 m is `small`, of 4.0 m `medium`; a wall shorter
    than 0.15 m is not a wall;
  - `go` is `nil` for |speed| =< the setting `go_nil_band` (0.1 m/s, the paper's value);
  - `turn` is `nil` for |angle| =< the setting `turn_nil_band` (default 5 degrees per
    control step).  The paper's `nil` is exactly 0 degrees, which a continuous
    demonstration never produces; with the band set to 0.0 the paper's table is exact.
    Otherwise the paper's table: `'slight-right'` in (-45, 0), `right` in (-135, -45],
    `'far-right'` =< -135, `'slight-left'` in (0, 45), `left` in [45, 135), `'far-left'`
    >= 135.

```
?- orientation(22.33, O).
O = front.

?- turn_description(-92.0, T).
T = right.
```
*/

:- setting(turn_nil_band, between(0.0, 45.0), 5.0,
           'A turn of at most this many degrees per control step is nil').
:- setting(go_nil_band, between(0.0, 1.0), 0.1,
           'A speed of at most this many m/s (either way) is nil').

%!  orientation(+AngleDeg, -Orientation) is det.
%
%   Orientation is the paper's sector of the bearing AngleDeg (degrees, any value; it is
%   first wrapped into (-180, 180]): one of `front`, `'left-front'`, `left`,
%   `'left-back'`, `back`, `'right-back'`, `right`, `'right-front'`.
%
%   @error type_error(number, AngleDeg)

orientation(AngleDeg, Orientation) :-
    checked_number(AngleDeg),
    wrap_degrees(AngleDeg, Angle),
    sector(Angle, Orientation).

sector(A, Orientation) :-
    (   A < -157.5
    ->  Orientation = back
    ;   A < -112.5
    ->  Orientation = 'right-back'
    ;   A < -67.5
    ->  Orientation = right
    ;   A < -22.5
    ->  Orientation = 'right-front'
    ;   A =< 22.5
    ->  Orientation = front
    ;   A =< 67.5
    ->  Orientation = 'left-front'
    ;   A =< 112.5
    ->  Orientation = left
    ;   A =< 157.5
    ->  Orientation = 'left-back'
    ;   Orientation = back
    ).

%!  distance_description(+Metres, -Description) is det.
%
%   Description is `hit` (=< 0.3 m), `close` (=< 1.5 m), `near` (=< 4.0 m) or `far`.
%
%   @error type_error(number, Metres)

distance_description(Metres, Description) :-
    checked_number(Metres),
    distance_class(Metres, Description).

distance_class(Metres, Description) :-
    (   Metres =< 0.3
    ->  Description = hit
    ;   Metres =< 1.5
    ->  Description = close
    ;   Metres =< 4.0
    ->  Description = near
    ;   Description = far
    ).

%!  wall_length(+Metres, -Length) is semidet.
%
%   Length is `small` (0.15 m to 1.5 m), `medium` (=< 4.0 m) or `large`.  Fails for a
%   segment shorter than 0.15 m: that is not a wall.
%
%   @error type_error(number, Metres)

wall_length(Metres, Length) :-
    checked_number(Metres),
    Metres >= 0.15,
    (   Metres =< 1.5
    ->  Length = small
    ;   Metres =< 4.0
    ->  Length = medium
    ;   Length = large
    ).

%!  go_description(+Speed, -Go) is det.
%
%   Go is `front` for Speed (m/s) above the setting `go_nil_band`, `back` below its
%   negation and `nil` in between (bounds included).
%
%   @error type_error(number, Speed)

go_description(Speed, Go) :-
    checked_number(Speed),
    cached_setting(go_nil_band, Band),
    (   Speed > Band
    ->  Go = front
    ;   Speed < -Band
    ->  Go = back
    ;   Go = nil
    ).

%!  turn_description(+AngleDeg, -Turn) is det.
%
%   Turn is the paper's description of a heading change of AngleDeg degrees in one control
%   step (counter-clockwise positive): `nil` within the dead band (setting
%   `turn_nil_band`, bounds included), else `'slight-right'`, `right`, `'far-right'`,
%   `'slight-left'`, `left` or `'far-left'` as in the module header.
%
%   @error type_error(number, AngleDeg)

turn_description(AngleDeg, Turn) :-
    checked_number(AngleDeg),
    cached_setting(turn_nil_band, Band),
    (   abs(AngleDeg) =< Band
    ->  Turn = nil
    ;   AngleDeg < 0
    ->  right_turn(AngleDeg, Turn)
    ;   left_turn(AngleDeg, Turn)
    ).

right_turn(A, Turn) :-
    (   A > -45
    ->  Turn = 'slight-right'
    ;   A > -135
    ->  Turn = right
    ;   Turn = 'far-right'
    ).

left_turn(A, Turn) :-
    (   A < 45
    ->  Turn = 'slight-left'
    ;   A < 135
    ->  Turn = left
    ;   Turn = 'far-left'
    ).

%!  wrap_degrees(+AngleDeg0, -AngleDeg) is det.
%
%   AngleDeg is AngleDeg0 wrapped into (-180, 180], as a float.
%
%   @error type_error(number, AngleDeg0)

wrap_degrees(AngleDeg0, AngleDeg) :-
    (   float(AngleDeg0),
        AngleDeg0 > -180.0,
        AngleDeg0 =< 180.0
    ->  AngleDeg = AngleDeg0            % already wrapped: what the arithmetic below gives
    ;   checked_number(AngleDeg0),
        A is AngleDeg0 - 360*floor((AngleDeg0+180)/360),
        (   A =:= -180
        ->  AngleDeg = 180.0
        ;   AngleDeg is float(A)
        )
    ).

%!  round_value(+Number, -Rounded) is det.
%
%   Rounded is Number rounded to two decimals (halfway cases away from zero, as round/1),
%   as a float: the precision of the numeric values in the paper's Table 2.
%
%   @error type_error(number, Number)

round_value(Number, Rounded) :-
    checked_number(Number),
    Rounded is round(Number*100)/100.0.

%!  point_description(+AngleDeg, +Metres, -Description) is det.
%
%   Description is `[Orientation, Distance, AngleDegRounded, MetresRounded]` of a point at
%   bearing AngleDeg, Metres away: orientation/2, distance_description/2 and round_value/2
%   of both, in one step (an r-state describes some fifteen points a frame).
%
%   @error type_error(number, X) if AngleDeg or Metres is not a number.

point_description(AngleDeg, Metres, [Orientation, Distance, AngleRounded, MetresRounded]) :-
    checked_number(AngleDeg),
    checked_number(Metres),
    wrap_degrees(AngleDeg, Angle),
    sector(Angle, Orientation),
    distance_class(Metres, Distance),
    AngleRounded is round(AngleDeg*100)/100.0,
    MetresRounded is round(Metres*100)/100.0.

%   checked_number(+X): X is a number; else the error of must_be(number, X).  The test
%   comes first: the predicates here run tens of times per frame.
checked_number(X) :-
    (   number(X)
    ->  true
    ;   must_be(number, X)
    ).

%!  orientation_name(?Orientation) is nondet.
%!  distance_name(?Description) is nondet.
%!  wall_length_name(?Length) is nondet.
%!  go_name(?Go) is nondet.
%!  turn_name(?Turn) is nondet.
%
%   The nominal values of each description, in the order the paper lists them.

orientation_name(front).
orientation_name('left-front').
orientation_name(left).
orientation_name('left-back').
orientation_name(back).
orientation_name('right-back').
orientation_name(right).
orientation_name('right-front').

distance_name(hit).
distance_name(close).
distance_name(near).
distance_name(far).

wall_length_name(small).
wall_length_name(medium).
wall_length_name(large).

go_name(front).
go_name(nil).
go_name(back).

turn_name('slight-right').
turn_name(right).
turn_name('far-right').
turn_name('slight-left').
turn_name(left).
turn_name('far-left').
turn_name(nil).
