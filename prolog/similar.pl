:- module(similar,
          [ rstate_descriptions/2,      % +RState, -Descriptions
            shared_descriptions/3,      % +Descriptions1, +Descriptions2, -Shared
            rstate_similarity/4,        % +RState, +Other, -Shared, -Unshared
            most_similar_rstate/4,      % +RState, +MinShared, -Key, -Shared
            most_similar_rstate_scan/4, % +RState, +MinShared, -Key, -Shared
            py_most_similar/3,          % +PyRState, +MinShared, -PyAnswer
            py_similarity/3             % +PyRState, +PyOther, -PyAnswer
          ]).
% Arithmetic compiled to virtual-machine instructions in this file (the flag is scoped to
% the file): the same functions on the same numbers, without a call to is/2 and the
% comparisons each (they are most of a frame's r-state).
:- set_prolog_flag(optimise, true).
:- use_module(library(error), [must_be/2, domain_error/2]).
:- use_module(library(apply), [maplist/3, foldl/4]).
:- use_module(library(lists),
              [append/2, clumped/2, member/2, nth0/3, numlist/3, reverse/2, selectchk/3]).
:- use_module(library(pairs), [group_pairs_by_key/2]).
:- use_module(rstate, [rstate_term/8]).
:- use_module(trace_db, [trace_db_shapes/2, trace_db_opened/1]).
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
%   Answered from an index of the DB's shapes by description (see "The index" below), in
%   a number of big-integer operations that grows with RState's descriptions, not with the
%   DB.  The answer is most_similar_rstate_scan/4's.
%
%   @error type_error(nonneg, MinShared)
%   @error domain_error(rstate, RState) if RState is not an r-state term.

most_similar_rstate(RState, MinShared, Key, Shared) :-
    must_be(nonneg, MinShared),
    rstate_parts(RState, Context, _, _, _, _),
    rstate_descriptions(RState, Descriptions),
    ensure_context(Context, ContextHash),
    sim_context(ContextHash, Context0, _, All),
    Context0 == Context,
    All =\= 0,
    clumped(Descriptions, Counted),
    foldl(count_postings(Context), Counted, [], Planes),
    most_shared(Planes, All, Candidates, Shared),
    Shared >= MinShared,
    fewest_descriptions(ContextHash, Candidates, Fewest),
    Position is lsb(Fewest),
    sim_position(ContextHash, Position, Key).

%   count_postings(+Context, +Description-Copies, +Planes0, -Planes): the posting sets of
%   Description for copies 1..Copies added to the counter Planes.
count_postings(Context, Description-Copies, Planes0, Planes) :-
    numlist(1, Copies, Ks),
    foldl(count_posting(Context, Description), Ks, Planes0, Planes).

count_posting(Context, Description, Copy, Planes0, Planes) :-
    term_hash(Context-Description-Copy, Hash),
    (   sim_posting(Hash, Context0, Description0, Copy, Set),
        Context0 == Context,
        Description0 == Description
    ->  add_to_counter(Planes0, Set, Planes)
    ;   Planes = Planes0
    ).

%   The counter is a list of bit planes, least significant first: bit P of plane I is bit
%   I of the number of posting sets added so far that hold position P (a bit-sliced
%   adder: each set added is a ripple of carries through the planes).
add_to_counter([], Carry, Planes) :-
    (   Carry =:= 0
    ->  Planes = []
    ;   Planes = [Carry]
    ).
add_to_counter([Plane0|Planes0], Carry, [Plane|Planes]) :-
    (   Carry =:= 0
    ->  Plane = Plane0,
        Planes = Planes0
    ;   Plane is Plane0 xor Carry,
        Carry1 is Plane0 /\ Carry,
        add_to_counter(Planes0, Carry1, Planes)
    ).

%   most_shared(+Planes, +All, -Candidates, -Shared): Candidates (a set of positions, a
%   subset of All) are the positions whose count is the largest, Shared; from the most
%   significant plane down, a plane that holds some of the remaining candidates keeps
%   only those.
most_shared(Planes, All, Candidates, Shared) :-
    reverse(Planes, FromTop),
    foldl(keep_highest, FromTop, All-0, Candidates-Shared).

keep_highest(Plane, Candidates0-Shared0, Candidates-Shared) :-
    Kept is Candidates0 /\ Plane,
    (   Kept =\= 0
    ->  Candidates = Kept,
        Shared is Shared0 * 2 + 1
    ;   Candidates = Candidates0,
        Shared is Shared0 * 2
    ).

%   The candidates with the fewest descriptions: sim_lengths/2 holds, per context, the set
%   of positions of each number of descriptions, in ascending order of that number.
fewest_descriptions(ContextHash, Candidates, Fewest) :-
    sim_lengths(ContextHash, Lengths),
    member(_-Set, Lengths),
    Fewest is Candidates /\ Set,
    Fewest =\= 0,
    !.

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

%   For each context (place, goal position, goal_reached) asked about, the DB's shapes in
%   it are numbered 0, 1, ... in the order of their first register (a new shape's first
%   register is the journal's last, so it takes the next number), and a set of those
%   positions is an integer, bit P for position P:
%
%     - `sim_context(Hash, Context, Next, All)`: Hash the term_hash/2 of Context, Next the
%       next free position, All the set of every position;
%     - `sim_position(Hash, Position, Key)`: the r-state key of the shape at Position;
%     - `sim_lengths(Hash, Lengths)`: `M-Set` for each number M of descriptions a shape of
%       the context has, ascending, Set its shapes;
%     - `sim_posting(PostingHash, Context, D, K, Set)`: the shapes that hold description D
%       at least K times (PostingHash the term_hash/2 of Context-D-K).
%
%   A query holding D Q times adds the sets of D for K = 1..Q to a bit-sliced counter, so
%   that each position counts the size of the multiset intersection of its shape with the
%   query (Shared); the positions of the largest count, then of the fewest descriptions
%   (so the fewest unshared), then the lowest position (the first register) make the
%   answer of the scan.  A context's index is made from trace_db_shapes/2 when first asked
%   about, and kept up to date by trace_db's shape_event/1 hook: a new shape joins it,
%   anything else (a removal, another DB) drops the whole index.

:- dynamic
    sim_context/4,                      % Hash, Context, Next, All
    sim_position/3,                     % Hash, Position, Key
    sim_lengths/2,                      % Hash, [M-Set, ...]
    sim_posting/5.                      % PostingHash, Context, Description, K, Set

:- multifile trace_db:shape_event/1.

trace_db:shape_event(reset) :-
    retractall(sim_context(_, _, _, _)),
    retractall(sim_position(_, _, _)),
    retractall(sim_lengths(_, _)),
    retractall(sim_posting(_, _, _, _, _)).
trace_db:shape_event(created(ShapeId, Context, Shape, Key, _First)) :-
    term_hash(Context, Hash),
    (   sim_context(Hash, Context0, Position, All0),
        Context0 == Context
    ->  retract(sim_context(Hash, Context0, Position, All0)),
        Next is Position + 1,
        All is All0 \/ (1 << Position),
        assertz(sim_context(Hash, Context, Next, All)),
        shape_descriptions(ShapeId, Shape, Descriptions, M),
        assertz(sim_position(Hash, Position, Key)),
        add_length(Hash, M, Position),
        forall(description_copy(Descriptions, Description, Copy),
               add_posting(Context, Description, Copy, Position))
    ;   true
    ).

%   ensure_context(+Context, -Hash): the index of Context is made (a DB is open).
ensure_context(Context, Hash) :-
    trace_db_opened(_),
    term_hash(Context, Hash),
    (   sim_context(Hash, Context0, _, _),
        Context0 == Context
    ->  true
    ;   trace_db_shapes(Context, Shapes),
        index_context(Hash, Context, Shapes)
    ).

index_context(Hash, Context, Shapes) :-
    length(Shapes, Count),
    All is (1 << Count) - 1,
    findall(M-Position,
            ( nth0(Position, Shapes, shape(_, ShapeId, Shape, Key)),
              shape_descriptions(ShapeId, Shape, _, M),
              assertz(sim_position(Hash, Position, Key))
            ),
            Lengths0),
    group_positions(Lengths0, Lengths),
    assertz(sim_lengths(Hash, Lengths)),
    findall((Description-Copy)-Position,
            ( nth0(Position, Shapes, shape(_, ShapeId, Shape, _)),
              shape_descriptions(ShapeId, Shape, Descriptions, _),
              description_copy(Descriptions, Description, Copy)
            ),
            Postings0),
    group_positions(Postings0, Postings),
    forall(member((Description-Copy)-Set, Postings),
           ( term_hash(Context-Description-Copy, PostingHash),
             assertz(sim_posting(PostingHash, Context, Description, Copy, Set))
           )),
    assertz(sim_context(Hash, Context, Count, All)).

%   group_positions(+Pairs, -Sets): Pairs of Group-Position become Group-Set, each Group
%   once, in standard order, Set the integer of its positions.
group_positions(Pairs, Sets) :-
    msort(Pairs, Sorted),
    group_pairs_by_key(Sorted, Grouped),
    maplist(positions_set, Grouped, Sets).

positions_set(Group-Positions, Group-Set) :-
    foldl(add_position, Positions, 0, Set).

add_position(Position, Set0, Set) :-
    Set is Set0 \/ (1 << Position).

%   description_copy(+Descriptions, -Description, -Copy) is nondet: Description is held
%   at least Copy times by the sorted list Descriptions.
description_copy(Descriptions, Description, Copy) :-
    clumped(Descriptions, Counted),
    member(Description-Copies, Counted),
    between(1, Copies, Copy).

add_length(Hash, M, Position) :-
    retract(sim_lengths(Hash, Lengths0)),
    (   selectchk(M-Set0, Lengths0, Rest)
    ->  Set is Set0 \/ (1 << Position),
        msort([M-Set|Rest], Lengths)
    ;   Set is 1 << Position,
        msort([M-Set|Lengths0], Lengths)
    ),
    assertz(sim_lengths(Hash, Lengths)).

add_posting(Context, Description, Copy, Position) :-
    term_hash(Context-Description-Copy, PostingHash),
    (   sim_posting(PostingHash, Context0, Description0, Copy, Set0),
        Context0 == Context,
        Description0 == Description
    ->  retract(sim_posting(PostingHash, Context0, Description0, Copy, Set0)),
        Set is Set0 \/ (1 << Position)
    ;   Set is 1 << Position
    ),
    assertz(sim_posting(PostingHash, Context, Description, Copy, Set)).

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
