:- use_module(rstate).
:- use_module(frame_facts).
:- use_module(library(settings), [setting/2, set_setting/2]).
:- use_module(library(lists), [reverse/2]).

% The 15 natural landmarks of the paper's Table 1, with the robot at the origin heading
% along +x and the goal at (5, -3): 5.83 m away at -30.96 degrees, right-front and far.
table1([ landmark(0.92, -17.60, 4.80, r),
         landmark(1.62, -7.54, 3.00, l),
         landmark(1.78, 17.60, 2.39, l),
         landmark(0.87, -35.70, 1.51, w),
         landmark(4.62, -8.55, 1.06, w),
         landmark(2.91, -6.54, 1.88, w),
         landmark(1.73, 23.63, 0.53, w),
         landmark(2.13, 53.80, 2.38, w),
         landmark(5.79, -14.58, 0.00, c),
         landmark(2.30, 31.68, 0.00, c),
         landmark(1.68, 22.33, 0.00, c),
         landmark(1.87, -170.00, 0.00, o),
         landmark(1.63, -150.00, 0.00, o),
         landmark(1.22, 170.00, 0.00, o),
         landmark(1.43, 150.00, 0.00, o)
       ]).

table1_frame :-
    table1(Landmarks),
    set_frame(frame(Landmarks, 'in-room', robot(0.0, 0.0, 0.0), goal(5.0, -3.0),
                    odometry(0.0, -92.0))).

frame_of(Landmarks) :-
    set_frame(frame(Landmarks, 'in-room', robot(0.0, 0.0, 0.0), goal(5.0, -3.0),
                    odometry(0.0, 0.0))).

% Table 2 with the paper's three inconsistencies corrected as docs/relational.md says:
% the corners at 31.68 and 22.33 degrees are labelled by the stated ranges (left-front
% and front; the paper has them the other way round), and the turn of 92 degrees to the
% right is -92 (counter-clockwise positive).
table2(( place('in-room'),
         doors_detected([[front, close, -12.57, 1.27]]),
         walls_detected([ ['right-front', close, medium, -35.7, 0.87],
                          [front, far, small, -8.55, 4.62],
                          [front, near, medium, -6.54, 2.91],
                          ['left-front', near, small, 23.63, 1.73],
                          ['left-front', near, medium, 53.80, 2.13]
                        ]),
         corners_detected([ [front, far, -14.58, 5.79],
                            ['left-front', near, 31.68, 2.30],
                            [front, near, 22.33, 1.68]
                          ]),
         obstacles_detected([ [back, near, -170.00, 1.87],
                              ['right-back', near, -150.00, 1.63],
                              [back, close, 170.00, 1.22],
                              ['left-back', close, 150.00, 1.43]
                            ]),
         goal_position(['right-front', far]),
         goal_reached(false)
       )).

:- begin_tests(table2, [setup(table1_frame), cleanup(clear_frame)]).

test(rstate, S == Expected) :-
    table2(Expected),
    rstate(S).
test(raction, A == (go(nil, 0.0), turn(right, -92.0))) :-
    raction(A).
test(door, Doors == [[front, close, -12.57, 1.27]]) :-
    doors_detected(Doors).
test(place, P == 'in-room') :-
    place(P).
test(goal, G == ['right-front', far]) :-
    goal_position(G).
test(goal_polar, [true((abs(A + 30.9638) < 1.0e-4, abs(D - 5.8310) < 1.0e-4))]) :-
    goal_polar(A, D).
% An r-state is a conjunction of facts that hold in its frame.
test(holds) :-
    rstate(S),
    call(S).

:- end_tests(table2).

:- begin_tests(door, [cleanup(clear_frame)]).

% The two discontinuities of Table 1 that make its door.
test(pair, [nondet, R-L == discontinuity(r, 1, 0.92, -17.6)-discontinuity(l, 2, 1.62, -7.54)]) :-
    table1_frame,
    door(R, L).
% "Followed by" is the next discontinuity by bearing, not the next in the list.
test(by_bearing, Doors == [[front, near, 0.0, 2.0]]) :-
    frame_of([ landmark(2.0, 10.0, 2.0, l),
               landmark(2.0, -10.0, 2.0, r)
             ]),
    doors_detected(Doors).
% An l before the r is no door.
test(wrong_order, Doors == []) :-
    frame_of([ landmark(2.0, -10.0, 2.0, l),
               landmark(2.0, 10.0, 2.0, r)
             ]),
    doors_detected(Doors).
% A discontinuity in between breaks the pair: r, r, l gives one door, of the second r.
test(next_only, Doors == [[front, near, 5.0, 3.0]]) :-
    frame_of([ landmark(3.0, -20.0, 2.0, r),
               landmark(3.0, 0.0, 2.0, r),
               landmark(3.0, 10.0, 2.0, l)
             ]),
    doors_detected(Doors).
test(two_doors, Doors == [[right, near, -80.0, 2.0], [left, near, 80.0, 2.0]]) :-
    frame_of([ landmark(2.0, 70.0, 1.0, r),
               landmark(2.0, -90.0, 1.0, r),
               landmark(2.0, 90.0, 1.0, l),
               landmark(2.0, -70.0, 1.0, l)
             ]),
    doors_detected(Doors).
% The gap of a door: 2 m away and 20 degrees apart the jambs are 0.69 m apart; 10 m away
% they are 3.47 m apart, too wide for a door; 1 m away and 2 degrees apart, 0.03 m, too
% narrow.
test(too_wide, Doors == []) :-
    frame_of([ landmark(10.0, -10.0, 2.0, r),
               landmark(10.0, 10.0, 2.0, l)
             ]),
    doors_detected(Doors).
test(too_narrow, Doors == []) :-
    frame_of([ landmark(1.0, -1.0, 2.0, r),
               landmark(1.0, 1.0, 2.0, l)
             ]),
    doors_detected(Doors).
test(width_setting, [ Doors == [[front, far, 0.0, 10.0]],
                      cleanup(set_setting(rstate:door_max_width, Max))
                    ]) :-
    setting(rstate:door_max_width, Max),
    set_setting(rstate:door_max_width, 4.0),
    frame_of([ landmark(10.0, -10.0, 2.0, r),
               landmark(10.0, 10.0, 2.0, l)
             ]),
    doors_detected(Doors).

:- end_tests(door).

:- begin_tests(predicates, [cleanup(clear_frame)]).

test(no_frame, [fail]) :-
    clear_frame,
    rstate(_).
test(short_wall_is_no_wall, Walls == [[front, near, small, 0.0, 2.0]]) :-
    frame_of([ landmark(2.0, 0.0, 0.14, w),
               landmark(2.0, 0.0, 0.15, w)
             ]),
    walls_detected(Walls).
test(empty, S == ( place('in-room'), doors_detected([]), walls_detected([]),
                   corners_detected([]), obstacles_detected([]),
                   goal_position(['right-front', far]), goal_reached(false) )) :-
    frame_of([]),
    rstate(S).
test(goal_reached, R == true) :-
    set_frame(frame([], 'in-corridor', robot(1.0, 1.0, 0.5), goal(1.5, 1.0),
                    odometry(0.0, 0.0))),
    goal_reached(R).
test(goal_not_reached, R == false) :-
    set_frame(frame([], 'in-corridor', robot(1.0, 1.0, 0.5), goal(1.5001, 1.0),
                    odometry(0.0, 0.0))),
    goal_reached(R).
% Heading pi/2 (facing +y): a goal at +x is to the right.
test(goal_bearing, G == [right, near]) :-
    set_frame(frame([], 'in-room', robot(0.0, 0.0, 1.5707963267948966), goal(2.0, 0.0),
                    odometry(0.0, 0.0))),
    goal_position(G).
test(goal_behind, G == [back, close]) :-
    set_frame(frame([], 'in-room', robot(0.0, 0.0, 0.0), goal(-1.0, 0.0),
                    odometry(0.0, 0.0))),
    goal_position(G).
test(go_front, A == (go(front, 0.48), turn('slight-left', 12.5))) :-
    set_frame(frame([], 'in-room', robot(0.0, 0.0, 0.0), goal(1.0, 0.0),
                    odometry(0.48, 12.5))),
    raction(A).
test(drift_is_nil, A == (go(back, -0.5), turn(nil, -3.0))) :-
    set_frame(frame([], 'in-room', robot(0.0, 0.0, 0.0), goal(1.0, 0.0),
                    odometry(-0.5, -3.0))),
    raction(A).

:- end_tests(predicates).

:- begin_tests(frame, [cleanup(clear_frame)]).

test(bad_kind, [error(domain_error(landmark_kind, x))]) :-
    frame_of([landmark(1.0, 0.0, 0.0, x)]).
test(negative_distance, [error(domain_error(non_negative_distance, -1.0))]) :-
    frame_of([landmark(-1.0, 0.0, 0.0, w)]).
test(bad_place, [error(domain_error(place, 'in-garden'))]) :-
    set_frame(frame([], 'in-garden', robot(0.0, 0.0, 0.0), goal(1.0, 0.0),
                    odometry(0.0, 0.0))).
test(bad_number, [error(type_error(number, fast))]) :-
    set_frame(frame([], 'in-room', robot(0.0, 0.0, 0.0), goal(1.0, 0.0),
                    odometry(fast, 0.0))).
% A rejected frame leaves the previous one in place.
test(atomic, P == 'in-door') :-
    set_frame(frame([], 'in-door', robot(0.0, 0.0, 0.0), goal(1.0, 0.0),
                    odometry(0.0, 0.0))),
    catch(frame_of([landmark(1.0, 0.0, 0.0, x)]), _, true),
    place(P).
test(order_kept, Is == [1, 2, 3]) :-
    frame_of([ landmark(1.0, 0.0, 0.0, o),
               landmark(1.0, 0.0, 0.0, o),
               landmark(1.0, 0.0, 0.0, o)
             ]),
    findall(I, frame_landmark(o, I, _, _, _), Is).

:- end_tests(frame).

:- begin_tests(rstate_key, [cleanup(clear_frame)]).

% With every element kind in the key (setting key_elements) ...
test(full_key, [ setup(key_elements([doors, walls, corners, obstacles])),
                 cleanup(key_elements([doors])),
                 K == ( place('in-room'),
                        doors_detected([[front, close]]),
                        walls_detected([ [front, far, small], [front, near, medium],
                                         ['left-front', near, medium],
                                         ['left-front', near, small],
                                         ['right-front', close, medium] ]),
                        corners_detected([[front, far], [front, near], ['left-front', near]]),
                        obstacles_detected([ [back, close], [back, near], ['left-back', close],
                                             ['right-back', near] ]),
                        goal_position(['right-front', far]),
                        goal_reached(false) ) ]) :-
    table1_frame,
    rstate(S),
    rstate_key(S, K).
% ... and by default, where only the doors among the elements make the key.
test(default_key, K == ( place('in-room'),
                         doors_detected([[front, close]]),
                         walls_detected([]),
                         corners_detected([]),
                         obstacles_detected([]),
                         goal_position(['right-front', far]),
                         goal_reached(false) )) :-
    table1_frame,
    rstate(S),
    rstate_key(S, K).
% The key does not depend on the order of the landmarks ...
test(order_independent, K1 == K2) :-
    table1(Landmarks),
    reverse(Landmarks, Reversed),
    frame_of(Landmarks),
    rstate(S1),
    frame_of(Reversed),
    rstate(S2),
    rstate_key(S1, K1),
    rstate_key(S2, K2).
% ... nor on the numbers, only on their descriptions ...
test(numbers_ignored) :-
    frame_of([landmark(2.0, 30.0, 1.0, w)]),
    rstate(S1),
    frame_of([landmark(3.9, 60.0, 1.4, w)]),
    rstate(S2),
    same_rstate(S1, S2).
% ... but counts matter: two walls are not one (when walls are in the key) ...
test(counts_matter, [ setup(key_elements([doors, walls, corners, obstacles])),
                      cleanup(key_elements([doors])),
                      fail ]) :-
    frame_of([landmark(2.0, 30.0, 1.0, w)]),
    rstate(S1),
    frame_of([landmark(2.0, 30.0, 1.0, w), landmark(2.5, 35.0, 1.0, w)]),
    rstate(S2),
    same_rstate(S1, S2).
% ... and walls do not split an r-state by default.
test(walls_left_out_by_default) :-
    frame_of([landmark(2.0, 30.0, 1.0, w)]),
    rstate(S1),
    frame_of([landmark(2.0, 30.0, 1.0, w), landmark(2.5, 35.0, 1.0, w)]),
    rstate(S2),
    same_rstate(S1, S2).
test(hash_is_integer, [true(integer(H))]) :-
    table1_frame,
    rstate(S),
    rstate_key(S, K),
    rstate_key_hash(K, H).
test(not_an_rstate, [error(domain_error(rstate, foo))]) :-
    rstate_key(foo, _).
test(bad_element, [error(domain_error(rstate, _))]) :-
    rstate_key(( place('in-room'), doors_detected([[front]]), walls_detected([]),
                 corners_detected([]), obstacles_detected([]),
                 goal_position([front, far]), goal_reached(false) ), _).
test(raction_key, K == (go(nil), turn(right))) :-
    raction_key((go(nil, 0.0), turn(right, -92.0)), K).
test(canonical, C == ( place('in-room'), doors_detected([]), walls_detected([]),
                       corners_detected([[front, near, 22.33, 1.68],
                                         ['left-front', near, 23.0, 1.7],
                                         ['left-front', near, 31.68, 2.3]]),
                       obstacles_detected([]), goal_position(['right-front', far]),
                       goal_reached(false) )) :-
    frame_of([ landmark(2.30, 31.68, 0.0, c),
               landmark(1.70, 23.0, 0.0, c),
               landmark(1.68, 22.33, 0.0, c)
             ]),
    rstate(S),
    rstate_canonical(S, C).

key_elements(Kinds) :-
    set_setting(rstate:key_elements, Kinds).

:- end_tests(rstate_key).
