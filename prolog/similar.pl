:- module(similar,
          [ rstate_descriptions/2,      % +RState, -Descriptions
            shared_descriptions/3,      % +Descriptions1, +Descriptions2, -Shared
            rstate_similarity/4,        % +RState, +Other, -Shared, -Unshared
            most_similar_rstate/4,      % +RState, +MinShared, -Key, -Shared
            most_similar_rstate_scan/4, % +RState, +MinShared, -Key, -Shared
            py_most_similar/3,          % +PyRState, +MinShared, -PyAnswer
            py_similarity/3             % +PyRState, +PyOther, -PyAnswer
          ]).
:- use_module(library(error), [must_be/2, domain_error/2]).
:- use_module(library(apply), [maplist/3, foldl/4]).
:- use_module(library(lists), [append/2, clumped/2, member/2]).
:- use_module(rstate, [rstate_term/8]).
:- use_module(trace_db, [trace_db_shapes/2]).
:- use_module(tsrrlca_bridge, [rstate_py/2, key_py/2]).

/** <module> The known r-state most similar to an unknown one

A robot moved to a new building meets r-states that the trace DB does not hold: nobody
demonstrated anything there.  Before asking its user for guidance it can act as in the
*most similar* r-state the DB does hold, if there is one close enough.

Similarity is a relational match over the nominal descriptions of the r-state predicates
(Section 4 of the paper).  Two r-states can only be similar when they agree on what the
policy is about: the same place/1, the same goal_position/1 and the same goal_reached/1.
Among the r-states that agree, the one sharing the most landmark descriptions is the most
similar: every door, wall, corner and obstacle is described by its nominal values
(`door(Orientation, Distance)`, `wall(Orientation, Distance, Length)`,
`corner(Orientation, Distance)`, `obstacle(Orientation, Distance)`), and two r-states share
as many descriptions as the multiset intersection of theirs holds (two doors
`[front, close]` match two, not one).  Ties go to the r-state whose descriptions differ
least, then to the register first added to the DB.

The r-state key (rstate_key/2) leaves walls, corners and obstacles out by default, but every
register of the DB keeps the full r-state, so the match compares full descriptions and
answers with the register's key, which is what the policy and the DB are indexed on.

```
?- most_similar_rstate(( place('in-room'),
                         doors_detected([[front, close, 2.0, 1.2]]),
                         walls_detected([[left, close, large, 88.0, 0.9]]),
                         corners_detected([]),
                         obstacles_detected([]),
                         goal_position([front, far]),
                         goal_reached(false)
                       ), 1, Key, Shared).
Key = (place('in-room'), doors_detected([[front, close]]), ...),
Shared = 2.
```
*/

%!  rstate_descriptions(+RState, -Descriptions) is det.
%
%   Descriptions is the sorted multiset (msort/2) of the nominal descriptions of every
%   door, wall, corner and obstacle of RState (an r-state as rstate/1 gives it, with its
%   numeric values), each tagged with its kind: `door(O, D)`, `wall(O, D, L)`,
%   `corner(O, D)`, `obstacle(O, D)`.
%
%   @error domain_error(rstate, RState) if RState is not an r-state term.

rstate_descriptions(RState, Descriptions) :-
    rstate_parts(RState, _Context, Doors, Walls, Corners, Obstacles),
    (   element_descriptions(Doors, Walls, Corners, Obstacles, All)
    ->  msort(All, Descriptions)
    ;   domain_error(rstate, RState)
    ).

element_descriptions(Doors, Walls, Corners, Obstacles, All) :-
    maplist(point_description(door), Doors, DoorDescriptions),
    maplist(wall_description, Walls, WallDescriptions),
    maplist(point_description(corner), Corners, CornerDescriptions),
    maplist(point_description(obstacle), Obstacles, ObstacleDescriptions),
    append([DoorDescriptions, WallDescriptions, CornerDescriptions, ObstacleDescriptions],
           All).

point_description(Kind, [Orientation, Distance|_], Description) :-
    Description =.. [Kind, Orientation, Distance].

wall_description([Orientation, Distance, Length|_], wall(Orientation, Distance, Length)).

%!  shared_descriptions(+Descriptions1, +Descriptions2, -Shared) is det.
%
%   Shared is the size of the multiset intersection of two sorted lists (msort/2 order):
%   how many descriptions the two have in common, duplicates counted.
%
%   @error type_error(list, Descriptions1) or type_error(list, Descriptions2)

shared_descriptions(Descriptions1, Descriptions2, Shared) :-
    must_be(list, Descriptions1),
    must_be(list, Descriptions2),
    shared_count(Descriptions1, Descriptions2, 0, Shared).

shared_count([], _, Shared, Shared) :-
    !.
shared_count(_, [], Shared, Shared) :-
    !.
shared_count([X|Xs], [Y|Ys], Shared0, Shared) :-
    compare(Order, X, Y),
    shared_step(Order, X, Xs, Y, Ys, Shared0, Shared).

shared_step(=, _, Xs, _, Ys, Shared0, Shared) :-
    Shared1 is Shared0 + 1,
    shared_count(Xs, Ys, Shared1, Shared).
shared_step(<, _, Xs, Y, Ys, Shared0, Shared) :-
    shared_count(Xs, [Y|Ys], Shared0, Shared).
shared_step(>, X, Xs, _, Ys, Shared0, Shared) :-
    shared_count([X|Xs], Ys, Shared0, Shared).

%!  rstate_similarity(+RState, +Other, -Shared, -Unshared) is semidet.
%
%   RState and Other have the same place, goal position and goal_reached; Shared is the
%   number of landmark descriptions they share (shared_descriptions/3) and Unshared the
%   number of those of either that the other lacks.  Fails when place or goal differ.
%
%   @error domain_error(rstate, R) if RState or Other is not an r-state term.

rstate_similarity(RState, Other, Shared, Unshared) :-
    rstate_parts(RState, Context, _, _, _, _),
    rstate_parts(Other, OtherContext, _, _, _, _),
    Context == OtherContext,
    rstate_descriptions(RState, Descriptions),
    rstate_descriptions(Other, OtherDescriptions),
    match(Descriptions, OtherDescriptions, Shared, Unshared).

match(Descriptions, OtherDescriptions, Shared, Unshared) :-
    shared_descriptions(Descriptions, OtherDescriptions, Shared),
    length(Descriptions, N),
    length(OtherDescriptions, M),
    Unshared is N + M - 2 * Shared.

%!  most_similar_rstate(+RState, +MinShared, -Key, -Shared) is semidet.
%
%   Key is the key of the r-state of the open trace DB most similar to RState (see the
%   module header): among the registers with the same place, goal position and
%   goal_reached, the one sharing the most descriptions with RState (at least MinShared),
%   ties to the fewest unshared descriptions, then to the register added first.  Shared is
%   the number of descriptions they share.  Fails when no register qualifies (or no DB is
%   open).
%
%   Answered from an index of the DB's shapes by description (see "The index" below):
%   only the shapes that share a description with RState are visited.  The answer is
%   most_similar_rstate_scan/4's.
%
%   @error type_error(nonneg, MinShared)
%   @error domain_error(rstate, RState) if RState is not an r-state term.

most_similar_rstate(RState, MinShared, Key, Shared) :-
    must_be(nonneg, MinShared),
    rstate_parts(RState, Context, _, _, _, _),
    rstate_descriptions(RState, Descriptions),
    length(Descriptions, N),
    ensure_context(Context),
    clumped(Descriptions, Counted),
    findall(ShapeId,
            ( member(Description-Copies, Counted),
              between(1, Copies, Copy),
              term_hash(Context-Description-Copy, Hash),
              sim_posting(Hash, Context0, Description0, Copy, ShapeId),
              Context0 == Context,
              Description0 == Description
            ),
            Ids),
    (   Ids == []
    ->  MinShared =:= 0,                % no shape shares anything: every one scores -(N+M)
        most_similar_rstate_scan(RState, MinShared, Key, Shared)
    ;   msort(Ids, Sorted),
        clumped(Sorted, Counts),
        foldl(better_counted(N, MinShared), Counts, none, best(_, _, Key, Shared))
    ).

%   better_counted(+N, +MinShared, +ShapeId-Shared, +Best0, -Best): better_shape/6 on a
%   shape of the index, `best(Score, First, Key, Shared)`; equal scores go to the smaller
%   First (the scan visits shapes in that order and keeps the first of equal scores).
better_counted(N, MinShared, ShapeId-Shared, Best0, Best) :-
    sim_shape(ShapeId, M, First, Key),
    Score is Shared * 10000 - (N + M - 2 * Shared),
    (   Shared >= MinShared,
        (   Best0 == none
        ;   Best0 = best(Score0, First0, _, _),
            (   Score > Score0
            ;   Score =:= Score0,
                First < First0
            )
        )
    ->  Best = best(Score, First, Key, Shared)
    ;   Best = Best0
    ).

%!  most_similar_rstate_scan(+RState, +MinShared, -Key, -Shared) is semidet.
%
%   most_similar_rstate/4 by visiting every shape of the DB with RState's place, goal
%   position and goal_reached (trace_db_shapes/2), in the order of their first register.

most_similar_rstate_scan(RState, MinShared, Key, Shared) :-
    must_be(nonneg, MinShared),
    rstate_parts(RState, Context, _, _, _, _),
    rstate_descriptions(RState, Descriptions),
    length(Descriptions, N),
    trace_db_shapes(Context, Shapes),
    foldl(better_shape(Descriptions, N, MinShared), Shapes, none, best(_, Key, Shared)).

                 /*******************************
                 *           THE INDEX          *
                 *******************************/

%   For each context (place, goal position, goal_reached) asked about, every shape of the
%   DB in it: `sim_shape(ShapeId, M, First, Key)` (M descriptions, First the offset of its
%   first register) and, for each description D it holds C times, the postings
%   `sim_posting(Hash, Context, D, K, ShapeId)` for K = 1..C (Hash the term_hash/2 of
%   Context-D-K, first-argument indexed): the shapes that hold D at least K times.  A query
%   holding D Q times counts, per shape, its postings of D for K = 1..Q, which is the size
%   of the multiset intersection.  A context's index is made from trace_db_shapes/2 when
%   first asked about, and kept up to date by trace_db's shape_event/1 hook: a new shape
%   joins it, anything else (a removal, another DB) drops the whole index.

:- dynamic
    sim_context/2,                      % Hash, Context: indexed
    sim_shape/4,                        % ShapeId, M, First, Key
    sim_posting/5.                      % Hash, Context, Description, K, ShapeId

:- multifile trace_db:shape_event/1.

trace_db:shape_event(reset) :-
    retractall(sim_context(_, _)),
    retractall(sim_shape(_, _, _, _)),
    retractall(sim_posting(_, _, _, _, _)).
trace_db:shape_event(created(ShapeId, Context, Shape, Key, First)) :-
    term_hash(Context, Hash),
    (   sim_context(Hash, Context0),
        Context0 == Context
    ->  index_shape(Context, ShapeId, Shape, Key, First)
    ;   true
    ).

ensure_context(Context) :-
    term_hash(Context, Hash),
    (   sim_context(Hash, Context0),
        Context0 == Context
    ->  true
    ;   trace_db_shapes(Context, Shapes),
        forall(member(shape(First, ShapeId, Shape, Key), Shapes),
               index_shape(Context, ShapeId, Shape, Key, First)),
        assertz(sim_context(Hash, Context))
    ).

index_shape(Context, ShapeId, Shape, Key, First) :-
    shape_descriptions(ShapeId, Shape, Descriptions, M),
    assertz(sim_shape(ShapeId, M, First, Key)),
    clumped(Descriptions, Counted),
    forall(( member(Description-Copies, Counted),
             between(1, Copies, Copy)
           ),
           ( term_hash(Context-Description-Copy, Hash),
             assertz(sim_posting(Hash, Context, Description, Copy, ShapeId))
           )).

%   better_shape(+Descriptions, +N, +MinShared, +Shape, +Best0, -Best): Best is the better
%   of Best0 and the DB's Shape (trace_db_shapes/2: the registers with one nominal
%   description, in the order of their first register), `best(Score, Key, Shared)` or
%   `none`.  Score orders candidates by Shared, then by fewer Unshared: descriptions are per
%   frame (tens), so Shared * 10000 - Unshared keeps the two apart; a later shape must
%   score higher to win, so ties go to the register added first.
better_shape(Descriptions, N, MinShared, shape(_, ShapeId, Shape, Key), Best0, Best) :-
    shape_descriptions(ShapeId, Shape, OtherDescriptions, M),
    shared_descriptions(Descriptions, OtherDescriptions, Shared),
    Score is Shared * 10000 - (N + M - 2 * Shared),
    (   Shared >= MinShared,
        (   Best0 == none
        ;   Best0 = best(Score0, _, _),
            Score > Score0
        )
    ->  Best = best(Score, Key, Shared)
    ;   Best = Best0
    ).

:- dynamic
    shape_cache/3.                      % ShapeId, Descriptions, Length

%   The descriptions of a DB shape (its id is never reused in a process, so they are kept).
shape_descriptions(ShapeId, shape(Doors, Walls, Corners, Obstacles), Descriptions, N) :-
    (   shape_cache(ShapeId, Descriptions, N)
    ->  true
    ;   element_descriptions(Doors, Walls, Corners, Obstacles, All),
        msort(All, Descriptions),
        length(Descriptions, N),
        assertz(shape_cache(ShapeId, Descriptions, N))
    ).

%!  py_most_similar(+PyRState, +MinShared, -PyAnswer) is det.
%!  py_similarity(+PyRState, +PyOther, -PyAnswer) is det.
%
%   most_similar_rstate/4 and rstate_similarity/4 on r-states in their Python shape
%   (module tsrrlca_bridge): PyAnswer is `-(PyKey, Shared)`, resp. `-(Shared, Unshared)`,
%   or `none` when the predicate fails.
%
%   @error domain_error(py_rstate, PyRState) for a term that is not in that shape.

py_most_similar(PyRState, MinShared, PyAnswer) :-
    py_rstate(PyRState, RState),
    (   most_similar_rstate(RState, MinShared, Key, Shared)
    ->  key_py(Key, PyKey),
        PyAnswer = -(PyKey, Shared)
    ;   PyAnswer = none
    ).

py_similarity(PyRState, PyOther, PyAnswer) :-
    py_rstate(PyRState, RState),
    py_rstate(PyOther, Other),
    (   rstate_similarity(RState, Other, Shared, Unshared)
    ->  PyAnswer = -(Shared, Unshared)
    ;   PyAnswer = none
    ).

py_rstate(PyRState, RState) :-
    (   rstate_py(RState, PyRState)
    ->  true
    ;   domain_error(py_rstate, PyRState)
    ).

rstate_parts(RState, context(Place, Goal, Reached), Doors, Walls, Corners, Obstacles) :-
    (   ground(RState),
        rstate_term(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached),
        is_list(Doors),
        is_list(Walls),
        is_list(Corners),
        is_list(Obstacles)
    ->  true
    ;   domain_error(rstate, RState)
    ).
