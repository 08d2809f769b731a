:- use_module(similar).
:- use_module(trace_db, [trace_db_open/1, trace_db_close/0, trace_db_add/4,
                         trace_db_remove_trace/1]).
:- use_module(library(yall)).
:- use_module(library(random), [random_member/2, random_between/3]).
:- use_module(library(apply), [maplist/2, foldl/4]).
:- use_module(library(aggregate), [aggregate_all/3]).
:- use_module(library(lists), [nth0/3]).
:- use_module(rstate, [rstate_key/2]).
:- use_module(library(filesex), [delete_directory_and_contents/1]).

% r-states written as rstate/1 gives them: in-room, goal ahead and far unless said otherwise.
rstate(Place, Goal, Doors, Walls, Corners, Obstacles,
       ( place(Place),
         doors_detected(Doors),
         walls_detected(Walls),
         corners_detected(Corners),
         obstacles_detected(Obstacles),
         goal_position(Goal),
         goal_reached(false)
       )).

% The r-state the robot is in: a door ahead, a long wall on the left, something behind.
query(S) :-
    rstate('in-room', [front, far], [[front, close, 2.0, 1.2]],
           [[left, close, large, 88.0, 0.9]], [], [[back, close, 170.0, 1.0]], S).

% Shares the wall only (1 shared, 3 unshared).
wall_only(S) :-
    rstate('in-room', [front, far], [[left, near, 80.0, 2.5]],
           [[left, close, large, 90.0, 0.8]], [], [], S).
% Shares all three and has a corner more (3 shared, 1 unshared).
all_three(S) :-
    rstate('in-room', [front, far], [[front, close, -3.0, 1.1]],
           [[left, close, large, 85.0, 1.0]], [[front, far, 5.0, 4.5]],
           [[back, close, -170.0, 0.9]], S).
% The same descriptions in another place, and with the goal elsewhere: never similar.
elsewhere(S) :-
    rstate('in-corridor', [front, far], [[front, close, 2.0, 1.2]],
           [[left, close, large, 88.0, 0.9]], [], [[back, close, 170.0, 1.0]], S).
other_goal(S) :-
    rstate('in-room', [left, far], [[front, close, 2.0, 1.2]],
           [[left, close, large, 88.0, 0.9]], [], [[back, close, 170.0, 1.0]], S).

action((go(front, 0.5), turn(nil, 0.0))).

fresh_db(Dir) :-
    tmp_file(similar_db, Dir),
    trace_db_open(Dir).

drop_db(Dir) :-
    trace_db_close,
    delete_directory_and_contents(Dir).

add(Trace, Frame, RState) :-
    action(A),
    trace_db_add(RState, A, Trace, Frame).

:- begin_tests(descriptions).

test(tagged_and_sorted, D == [door(front, close), obstacle(back, close), wall(left, close, large)]) :-
    query(S),
    rstate_descriptions(S, D).
test(duplicates_kept, D == [door(front, close), door(front, close)]) :-
    rstate('in-room', [front, far], [[front, close, 1.0, 1.0], [front, close, -1.0, 1.2]],
           [], [], [], S),
    rstate_descriptions(S, D).
test(not_an_rstate, [error(domain_error(rstate, foo))]) :-
    rstate_descriptions(foo, _).
test(bad_element, [error(domain_error(rstate, _))]) :-
    rstate('in-room', [front, far], [nonsense], [], [], [], S),
    rstate_descriptions(S, _).

:- end_tests(descriptions).

:- begin_tests(shared).

test(multiset_intersection, N == 2) :-
    shared_descriptions([a, a, b, c], [a, b, b, d], N).
test(repeated_both_sides, N == 2) :-
    shared_descriptions([a, a, a], [a, a], N).
test(empty, N == 0) :-
    shared_descriptions([], [a], N).
test(disjoint, N == 0) :-
    shared_descriptions([a, c], [b, d], N).
test(not_a_list, [error(type_error(list, foo))]) :-
    shared_descriptions(foo, [], _).

:- end_tests(shared).

:- begin_tests(similarity).

test(counts, Shared-Unshared == 3-1) :-
    query(Q),
    all_three(S),
    rstate_similarity(Q, S, Shared, Unshared).
test(symmetric, S1-U1 == S2-U2) :-
    query(Q),
    wall_only(S),
    rstate_similarity(Q, S, S1, U1),
    rstate_similarity(S, Q, S2, U2).
test(itself, Shared-Unshared == 3-0) :-
    query(Q),
    rstate_similarity(Q, Q, Shared, Unshared).
test(other_place, [fail]) :-
    query(Q),
    elsewhere(S),
    rstate_similarity(Q, S, _, _).
test(other_goal, [fail]) :-
    query(Q),
    other_goal(S),
    rstate_similarity(Q, S, _, _).

:- end_tests(similarity).

:- begin_tests(most_similar, [setup(fresh_db(Dir)), cleanup(drop_db(Dir))]).

test(most_shared_wins, Key-Shared == Expected-3) :-
    query(Q),
    wall_only(W),
    all_three(A),
    elsewhere(E),
    other_goal(G),
    add(t, 0, W),
    add(t, 1, E),
    add(t, 2, A),
    add(t, 3, G),
    rstate_key(A, Expected),
    most_similar_rstate(Q, 1, Key, Shared).
test(at_least_min_shared, [fail]) :-
    query(Q),
    most_similar_rstate(Q, 4, _, _).
test(bad_min_shared, [error(type_error(nonneg, -1))]) :-
    query(Q),
    most_similar_rstate(Q, -1, _, _).

:- end_tests(most_similar).

:- begin_tests(ties, [setup(fresh_db(Dir)), cleanup(drop_db(Dir))]).

% Two registers sharing one description each, with as many unshared: the first added wins.
test(first_added, Key == Expected) :-
    query(Q),
    rstate('in-room', [front, far], [[front, close, 0.0, 1.0]], [], [], [], First),
    rstate('in-room', [front, far], [], [], [], [[back, close, 170.0, 1.0]], Second),
    add(t, 0, First),
    add(t, 1, Second),
    rstate_key(First, Expected),
    most_similar_rstate(Q, 1, Key, _).
test(fewer_unshared_wins, Key == Expected) :-
    query(Q),
    % Both share the door only; Worse has a wall more (3 unshared against 2), so Better
    % wins although it was added later.
    rstate('in-room', [front, far], [[front, close, 0.0, 1.0]], [[right, far, small, -90.0, 5.0]],
           [], [], Worse),
    rstate('in-room', [front, far], [[front, close, 0.0, 1.0]], [], [], [], Better),
    add(u, 0, Worse),
    add(u, 1, Better),
    rstate_key(Better, Expected),
    most_similar_rstate(Q, 1, Key, _).

:- end_tests(ties).

:- begin_tests(no_db).

test(nothing_open, [fail]) :-
    query(Q),
    most_similar_rstate(Q, 0, _, _).

:- end_tests(no_db).

% The index against the scan it replaced: on a DB of random r-states (two places, two goal
% positions, random doors, walls, corners and obstacles, some registers repeating an earlier
% r-state, one trace removed), most_similar_rstate/4 gives the answer of a scan over every
% register in the order added (the same landmarks in another place among them), scored as before (Shared * 10000 - Unshared, the first
% register of the best score), for random queries and every MinShared from 0 to 3.

random_rstate(S) :-
    random_member(Place, ['in-room', 'in-corridor', 'in-door']),
    random_member(Goal, [[front, far], [left, near]]),
    random_elements(point, Doors),
    random_elements(wall, Walls),
    random_elements(point, Corners),
    random_elements(point, Obstacles),
    rstate(Place, Goal, Doors, Walls, Corners, Obstacles, S).

random_elements(Shape, Elements) :-
    random_between(0, 3, N),
    length(Elements, N),
    maplist(random_element(Shape), Elements).

random_element(point, [O, D, 1.0, 2.0]) :-
    random_member(O, [front, left, right]),
    random_member(D, [hit, close, far]).
random_element(wall, [O, D, L, 1.0, 2.0]) :-
    random_member(O, [front, left]),
    random_member(D, [close, far]),
    random_member(L, [small, large]).

scan_most_similar(RState, MinShared, Key, Shared) :-
    rstate_descriptions(RState, Descriptions),
    RState = (place(P), _, _, _, _, goal_position(G), goal_reached(R)),
    Pattern = (place(P), doors_detected(_), walls_detected(_), corners_detected(_),
               obstacles_detected(_), goal_position(G), goal_reached(R)),
    aggregate_all(max(Score, Key0-Shared0),
                  ( copy_term(Pattern, Key0),
                    trace_db:trace_db_register(Key0, Other, _, _, _),
                    rstate_descriptions(Other, OtherDescriptions),
                    shared_descriptions(Descriptions, OtherDescriptions, Shared0),
                    length(Descriptions, N),
                    length(OtherDescriptions, M),
                    Shared0 >= MinShared,
                    Score is Shared0 * 10000 - (N + M - 2 * Shared0)
                  ),
                  max(_, Key-Shared)).

answer(Goal, Key-Shared) :-
    (   call(Goal, Key, Shared)
    ->  true
    ;   Key = none,
        Shared = none
    ).

:- begin_tests(index_as_scan, [setup(fresh_db(Dir)), cleanup(drop_db(Dir))]).

test(random_queries, Differences == []) :-
    set_random(seed(16)),
    findall(S, ( between(1, 150, _), random_rstate(S) ), States),
    foldl([S, F0, F]>>( add(t, F0, S), F is F0 + 1 ), States, 0, _),
    forall(( between(0, 20, I), nth0(I, States, S) ), add(again, I, S)),
    forall(( between(0, 20, I), nth0(I, States, S0) ),
           ( S0 = (_, Ds, Ws, Cs, Os, _, R),
             add(moved, I, (place('in-door'), Ds, Ws, Cs, Os, goal_position([front, far]), R))
           )),
    forall(( between(1, 10, F) ), ( random_rstate(S), add(gone, F, S) )),
    trace_db_remove_trace(gone),
    findall(Q-Min-Scan-Index,
            ( between(1, 60, _),
              random_rstate(Q),
              between(0, 3, Min),
              answer(scan_most_similar(Q, Min), Scan),
              answer(most_similar_rstate(Q, Min), Index),
              Scan \== Index
            ),
            Differences).

:- end_tests(index_as_scan).
