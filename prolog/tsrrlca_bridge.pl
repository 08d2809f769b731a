:- module(tsrrlca_bridge,
          [ py_frame/2,                 % +PyFrame, -Frame
            py_rstate_raction/2,        % +PyFrame, -PyPair
            rstate_py/2,                % ?RState, ?PyRState
            raction_py/2,               % ?RAction, ?PyRAction
            key_py/2,                   % ?Key, ?PyKey
            py_rstate_key/3,            % +Kinds, +PyRState, -PyKey
            py_record/2,                % +PyItems, -PyRegisters
            py_add/2,                   % +PyRegisters, -Count
            py_registers/2,             % +PyKey, -PyRegisters
            py_ractions/2,              % +PyKey, -PyCounts
            py_rstate_keys/1,           % -PyKeys
            py_set_settings/1,          % +PySettings
            py_settings/1,              % -PySettings
            py_default_key_elements/1,  % -Kinds
            error_kind/2                % +Error, -Kind
          ]).
% Arithmetic compiled to virtual-machine instructions in this file (the flag is scoped to
% the file): the same functions on the same numbers, without a call to is/2 and the
% comparisons each (they are most of a frame's r-state).
:- set_prolog_flag(optimise, true).
:- use_module(library(error), [must_be/2, domain_error/2]).
:- use_module(library(apply), [maplist/3, maplist/2]).
:- use_module(library(settings), [setting/2, set_setting/2]).
:- use_module(frame_facts, [set_frame/1]).
:- use_module(rstate,
              [rstate/1, raction/1, rstate_key/3, key_elements/1, checked_key_elements/2]).
:- use_module(trace_db,
              [ trace_db_add_all/1,
                trace_db_registers/2,
                trace_db_ractions/2,
                trace_db_rstate/1
              ]).

/** <module> The shapes in which r-states cross to and from Python

janus passes a Python tuple as a term `-(A1, ..., An)`, a list as a list and a string as
an atom; on the way back the same.  The predicates here translate between those shapes
and the terms of modules `frame_facts`, `rstate` and `trace_db`, so that the Python side
crosses the boundary once per frame (or once per trace) with plain data:

  - PyFrame: `-(Landmarks, Place, X, Y, Theta, GX, GY, Speed, TurnDeg, Walls)`, Landmarks
    a list of `-(Distance, AngleDeg, Attribute, Kind)`, Walls a list of `-(X1, Y1, X2, Y2)`
    (the wall segments, frame_facts:set_frame/1); without Walls, a frame has none;
  - PyRState: `-(Place, Doors, Walls, Corners, Obstacles, GoalOrientation, GoalDistance,
    Reached)`, the element lists as in rstate/1;
  - PyRAction: `-(Go, Speed, Turn, AngleDeg)`;
  - PyKey: PyRState with the nominal element lists of rstate_key/2;
  - a register: `-(PyRState, PyRAction, Trace, Frame)`.

```
?- py_rstate_raction(-([-(0.92, -17.6, 4.8, r), -(1.62, -7.54, 3.0, l)], 'in-room',
                       0.0, 0.0, 0.0, 5.0, -3.0, 0.0, -92.0), P).
P = -(-('in-room', [[front, close, -12.57, 1.27]], [], [], [], 'right-front', far,
        false),
      -(nil, 0.0, right, -92.0)).
```
*/

%!  py_frame(+PyFrame, -Frame) is det.
%
%   Frame is the set_frame/1 term of PyFrame.
%
%   @error domain_error(py_frame, PyFrame) if PyFrame has the wrong shape.

py_frame(-(Landmarks0, Place, X, Y, Theta, GX, GY, Speed, TurnDeg, Walls0),
         frame(Landmarks, Place, robot(X, Y, Theta), goal(GX, GY),
               odometry(Speed, TurnDeg), Walls)) :-
    is_list(Landmarks0),
    is_list(Walls0),
    !,
    py_landmarks(Landmarks0, Landmarks),
    maplist(py_wall_segment, Walls0, Walls).
py_frame(-(Landmarks0, Place, X, Y, Theta, GX, GY, Speed, TurnDeg),
         frame(Landmarks, Place, robot(X, Y, Theta), goal(GX, GY),
               odometry(Speed, TurnDeg))) :-
    is_list(Landmarks0),
    !,
    maplist(py_landmark, Landmarks0, Landmarks).
py_frame(PyFrame, _) :-
    domain_error(py_frame, PyFrame).

py_landmarks([], []).
py_landmarks([PyLandmark|PyLandmarks], [Landmark|Landmarks]) :-
    py_landmark(PyLandmark, Landmark),
    py_landmarks(PyLandmarks, Landmarks).

py_landmark(-(Distance, AngleDeg, Attribute, Kind),
            landmark(Distance, AngleDeg, Attribute, Kind)) :-
    !.
py_landmark(PyLandmark, _) :-
    domain_error(py_landmark, PyLandmark).

py_wall_segment(-(X1, Y1, X2, Y2), wall_segment(X1, Y1, X2, Y2)) :-
    !.
py_wall_segment(PyWall, _) :-
    domain_error(py_wall_segment, PyWall).

%!  py_rstate_raction(+PyFrame, -PyPair) is det.
%
%   Make PyFrame the current frame; PyPair is `-(PyRState, PyRAction)` of its r-state and
%   r-action.

py_rstate_raction(PyFrame, -(PyRState, PyRAction)) :-
    frame_rstate_raction(PyFrame, RState, RAction),
    rstate_py(RState, PyRState),
    raction_py(RAction, PyRAction).

frame_rstate_raction(PyFrame, RState, RAction) :-
    py_frame(PyFrame, Frame),
    set_frame(Frame),
    rstate(RState),
    raction(RAction).

%!  rstate_py(?RState, ?PyRState) is semidet.
%!  raction_py(?RAction, ?PyRAction) is semidet.
%!  key_py(?Key, ?PyKey) is semidet.
%
%   Translate between an r-state, r-action or key and its Python shape (either way).

rstate_py(( place(Place),
            doors_detected(Doors),
            walls_detected(Walls),
            corners_detected(Corners),
            obstacles_detected(Obstacles),
            goal_position([GoalOrientation, GoalDistance]),
            goal_reached(Reached)
          ),
          -(Place, Doors, Walls, Corners, Obstacles, GoalOrientation, GoalDistance,
            Reached)).

raction_py((go(Go, Speed), turn(Turn, AngleDeg)), -(Go, Speed, Turn, AngleDeg)).

key_py(Key, PyKey) :-
    rstate_py(Key, PyKey).

%!  py_rstate_key(+Kinds, +PyRState, -PyKey) is det.
%
%   PyKey is the key of PyRState on the key elements Kinds (rstate_key/3; atoms or
%   strings).
%
%   @error domain_error(rstate, RState) if PyRState is not an r-state.
%   @error domain_error(key_element_spec, Spec) for an entry of Kinds that is not one.

py_rstate_key(Kinds0, PyRState, PyKey) :-
    checked_key_elements(Kinds0, Kinds),
    py_to_rstate(PyRState, RState),
    rstate_key(Kinds, RState, Key),
    key_py(Key, PyKey).

py_to_rstate(PyRState, RState) :-
    (   rstate_py(RState, PyRState)
    ->  true
    ;   domain_error(py_rstate, PyRState)
    ).

py_to_raction(PyRAction, RAction) :-
    (   raction_py(RAction, PyRAction)
    ->  true
    ;   domain_error(py_raction, PyRAction)
    ).

py_to_key(PyKey, Key) :-
    (   key_py(Key, PyKey)
    ->  true
    ;   domain_error(py_key, PyKey)
    ).

%!  py_record(+PyItems, -PyRegisters) is det.
%
%   For each `-(PyFrame, Trace, Frame)` of PyItems, in order, compute the frame's r-state
%   and r-action and add them to the open trace DB as frame Frame of trace Trace (all
%   or, on an error, none).  PyRegisters are the registers added.

py_record(PyItems, PyRegisters) :-
    must_be(list, PyItems),
    maplist(record_item, PyItems, Registers),
    trace_db_add_all(Registers),
    maplist(register_py, Registers, PyRegisters).

record_item(-(PyFrame, Trace, Frame), register(RState, RAction, Trace, Frame)) :-
    !,
    frame_rstate_raction(PyFrame, RState, RAction).
record_item(Item, _) :-
    domain_error(py_record_item, Item).

%!  py_add(+PyRegisters, -Count) is det.
%
%   Add registers given in their Python shape to the open trace DB (all or none); Count is
%   how many were added.

py_add(PyRegisters, Count) :-
    must_be(list, PyRegisters),
    maplist(py_register, PyRegisters, Registers),
    trace_db_add_all(Registers),
    length(Registers, Count).

py_register(-(PyRState, PyRAction, Trace, Frame), register(RState, RAction, Trace, Frame)) :-
    !,
    py_to_rstate(PyRState, RState),
    py_to_raction(PyRAction, RAction).
py_register(PyRegister, _) :-
    domain_error(py_register, PyRegister).

%!  py_registers(+PyKey, -PyRegisters) is det.
%
%   PyRegisters are the registers of the r-state with key PyKey, in the order added.

py_registers(PyKey, PyRegisters) :-
    py_to_key(PyKey, Key),
    trace_db_registers(Key, Registers),
    maplist(register_py, Registers, PyRegisters).

register_py(register(RState, RAction, Trace, Frame),
            -(PyRState, PyRAction, Trace, Frame)) :-
    rstate_py(RState, PyRState),
    raction_py(RAction, PyRAction).

%!  py_ractions(+PyKey, -PyCounts) is det.
%
%   PyCounts lists `-(Go, Turn, Count)` for each r-action demonstrated in the r-state with
%   key PyKey.

py_ractions(PyKey, PyCounts) :-
    py_to_key(PyKey, Key),
    trace_db_ractions(Key, Counts),
    maplist(count_py, Counts, PyCounts).

count_py((go(Go), turn(Turn))-Count, -(Go, Turn, Count)).

%!  py_rstate_keys(-PyKeys) is det.
%
%   PyKeys are the keys of the r-states in the trace DB, in the order of their first
%   register.

py_rstate_keys(PyKeys) :-
    findall(PyKey, ( trace_db_rstate(Key), key_py(Key, PyKey) ), PyKeys).

%!  py_set_settings(+PySettings) is det.
%!  py_settings(-PySettings) is det.
%
%   Set or read the settings of the r-state predicates, a list of `-(Name, Value)` with
%   Name one of `turn_nil_band`, `go_nil_band` (module `discretization`),
%   `door_min_width`, `door_max_width` and `goal_reached_radius` (module `rstate`).
%
%   @error domain_error(rstate_setting, Name) for another Name.

py_set_settings(PySettings) :-
    must_be(list, PySettings),
    maplist(set_py_setting, PySettings).

set_py_setting(-(Name, Value)) :-
    setting_module(Name, Module),
    !,
    set_setting(Module:Name, Value).
set_py_setting(Setting) :-
    domain_error(rstate_setting, Setting).

py_settings(PySettings) :-
    findall(-(Name, Value),
            ( setting_module(Name, Module),
              setting(Module:Name, Value)
            ),
            PySettings).

%!  py_default_key_elements(-Kinds) is det.
%
%   Kinds is the default r-state key, the setting `rstate:key_elements` (the key of an
%   interactive session).  The Python side never changes it: it passes its key to each
%   predicate that needs one (py_rstate_key/3, trace_db:trace_db_open/3).

py_default_key_elements(Kinds) :-
    key_elements(Kinds).

setting_module(turn_nil_band, discretization).
setting_module(go_nil_band, discretization).
setting_module(door_min_width, rstate).
setting_module(door_max_width, rstate).
setting_module(goal_reached_radius, rstate).

%!  error_kind(+Error, -Kind) is det.
%
%   Kind is `database` for a trace DB error (`error(tsrrlca_db(_), _)`), else `prolog`.

error_kind(Error, Kind) :-
    (   subsumes_term(error(tsrrlca_db(_), _), Error)
    ->  Kind = database
    ;   Kind = prolog
    ).
