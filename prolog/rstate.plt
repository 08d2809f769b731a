:- use_module(rstate).
:- use_module(frame_facts).
:- use_module(library(settings), [setting/2, set_setting/2]).
:- use_module(library(lists), [reverse/2, member/2]).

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
% Table 1 is r, l, l: the first l closes the door, the second finds none open.
test(table1_one_door, Pairs == [1-2]) :-
    table1_frame,
    findall(I-J, door(discontinuity(r, I, _, _), discontinuity(l, J, _, _)), Pairs).
% "Followed by" is by bearing, not by the order of the list.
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
% r, r, l: the l closes the most recent r (0.52 m from it).
test(most_recent_r, Doors == [[front, near, 5.0, 3.0]]) :-
    frame_of([ landmark(3.0, -20.0, 2.0, r),
               landmark(3.0, 0.0, 2.0, r),
               landmark(3.0, 10.0, 2.0, l)
             ]),
    doors_detected(Doors).
% r, r, l where the second r is 0.17 m from the l, too narrow: the l closes the first r
% (1.04 m), a door in front of something seen through it.
test(past_an_implausible_r, Doors == [[front, near, 0.0, 2.0]]) :-
    frame_of([ landmark(2.0, -15.0, 2.0, r),
               landmark(2.0, 10.0, 2.0, r),
               landmark(2.0, 15.0, 2.0, l)
             ]),
    doors_detected(Doors).
% ... and the r it passed is dropped: the next l (0.52 m from it) closes nothing.
test(inner_r_dropped, Doors == [[front, near, 0.0, 2.0]]) :-
    frame_of([ landmark(2.0, -15.0, 2.0, r),
               landmark(2.0, 10.0, 2.0, r),
               landmark(2.0, 15.0, 2.0, l),
               landmark(2.0, 25.0, 2.0, l)
             ]),
    doors_detected(Doors).
% A door seen through a door, r r l l: jambs 2 m away at -15 and 15 degrees (1.04 m
% apart), and 4 m away at -5 and 5 degrees (0.70 m apart).  Listed by their r's.
test(nested, Doors == [[front, near, 0.0, 2.0], [front, near, 0.0, 4.0]]) :-
    frame_of([ landmark(2.0, 15.0, 2.0, l),
               landmark(4.0, 5.0, 2.0, l),
               landmark(4.0, -5.0, 2.0, r),
               landmark(2.0, -15.0, 2.0, r)
             ]),
    doors_detected(Doors).
% An l closes one door at most, an r is closed at most once.
test(one_l_one_door, Doors == [[front, near, -2.5, 2.0]]) :-
    frame_of([ landmark(2.0, -15.0, 2.0, r),
               landmark(2.0, 10.0, 2.0, l),
               landmark(2.0, 15.0, 2.0, l)
             ]),
    doors_detected(Doors).
test(two_doors, Doors == [[right, near, -80.0, 2.0], [left, near, 80.0, 2.0]]) :-
    frame_of([ landmark(2.0, 70.0, 1.0, r),
               landmark(2.0, -90.0, 1.0, r),
               landmark(2.0, 90.0, 1.0, l),
               landmark(2.0, -70.0, 1.0, l)
             ]),
    doors_detected(Doors).
% An r and an l at the same bearing: the sweep meets the l first, so the r pairs with the
% l at 20 degrees (0.69 m), not with the one behind it (1.0 m).  -0.0 is 0.0.
test(equal_bearing_l_first, Doors == [[front, near, 10.0, 2.0]]) :-
    frame_of([ landmark(2.0, -0.0, 1.0, r),
               landmark(3.0, 0.0, 1.0, l),
               landmark(2.0, 20.0, 1.0, l)
             ]),
    doors_detected(Doors).
% By bearing (-0.0 is 0.0), then l first, then by distance, then by position.
test(sweep_order, Is == [2, 4, 1, 3]) :-
    frame_of([ landmark(2.0, 0.0, 1.0, r),
               landmark(3.0, 0.0, 1.0, l),
               landmark(2.0, 0.0, 1.0, r),
               landmark(1.0, -0.0, 1.0, r),
               landmark(2.0, 5.0, 1.0, w)
             ]),
    discontinuity_sweep(Ds),
    findall(I, member(discontinuity(_, I, _, _), Ds), Is).
% The gap of a door: 2 m away and 20 degrees apart the jambs are 0.69 m apart; 10 m away
% they are 3.47 m apart, too wide for a door; 1 m away and 2 degrees apart, 0.03 m, too
% narrow; 3 m away and 28 degrees apart, 1.45 m, wider than 1.4 m.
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
test(corridor_mouth, Doors == []) :-
    frame_of([ landmark(3.0, -14.0, 2.0, r),
               landmark(3.0, 14.0, 2.0, l)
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

% Wall segments.  The jambs of a door 2 m ahead, at -15 and 15 degrees, are at
% (1.93, -0.52) and (1.93, 0.52): the door line runs along y.
door_ahead([ landmark(2.0, -15.0, 2.0, r),
             landmark(2.0, 15.0, 2.0, l)
           ]).

frame_with_walls(Walls) :-
    door_ahead(Landmarks),
    set_frame(frame(Landmarks, 'in-room', robot(0.0, 0.0, 0.0), goal(5.0, -3.0),
                    odometry(0.0, 0.0), Walls)).

% The wall the door is in, ending at both jambs: a door.
test(in_wall_line, Doors == [[front, near, 0.0, 2.0]]) :-
    frame_with_walls([ wall_segment(1.93, -2.0, 1.93, -0.52),
                       wall_segment(1.93, 0.52, 1.93, 2.0)
                     ]),
    doors_detected(Doors).
% A wall that ends at the right jamb and runs away from the robot, square to the door
% line (the side of a table): no door.
test(across_the_door_line, Doors == []) :-
    frame_with_walls([wall_segment(1.93, -0.52, 3.0, -0.52)]),
    doors_detected(Doors).
% The same at the left jamb.
test(across_at_the_left_jamb, Doors == []) :-
    frame_with_walls([ wall_segment(1.93, -2.0, 1.93, -0.52),
                       wall_segment(3.0, 0.52, 1.93, 0.52)
                     ]),
    doors_detected(Doors).
% One wall ending at the jamb along the door line is enough.
test(one_wall_along_is_enough, Doors == [[front, near, 0.0, 2.0]]) :-
    frame_with_walls([ wall_segment(1.93, -0.52, 3.0, -0.52),
                       wall_segment(1.93, -2.0, 1.93, -0.52)
                     ]),
    doors_detected(Doors).
% A wall that does not end at a jamb (0.2 m away) does not count.
test(wall_not_at_a_jamb, Doors == [[front, near, 0.0, 2.0]]) :-
    frame_with_walls([wall_segment(2.13, -0.52, 3.0, -0.52)]),
    doors_detected(Doors).
% Within 25 degrees of the door line (here 20) a wall runs along it; at 30 it does not.
test(wall_at_20_degrees, Doors == [[front, near, 0.0, 2.0]]) :-
    X is 1.93 - sin(20*pi/180),
    Y is -0.52 - cos(20*pi/180),
    frame_with_walls([wall_segment(X, Y, 1.93, -0.52)]),
    doors_detected(Doors).
test(wall_at_30_degrees, Doors == []) :-
    X is 1.93 - sin(30*pi/180),
    Y is -0.52 - cos(30*pi/180),
    frame_with_walls([wall_segment(X, Y, 1.93, -0.52)]),
    doors_detected(Doors).
% The wall check decides which r an l closes: a wall ends at the inner r's jamb square
% to the line to the l, so the l closes the outer r.
test(wall_check_in_the_sweep, Doors == [[front, near, -2.5, 2.0]]) :-
    set_frame(frame([ landmark(2.0, -15.0, 2.0, r),
                      landmark(2.0, -5.0, 2.0, r),
                      landmark(2.0, 10.0, 2.0, l)
                    ],
                    'in-room', robot(0.0, 0.0, 0.0), goal(5.0, -3.0), odometry(0.0, 0.0),
                    [wall_segment(1.99, -0.17, 3.0, -0.17)])),
    doors_detected(Doors).
test(wall_segments_listed, Ws == [1-(1.0, 2.0, 3.0, 4.0), 2-(0.0, 0.0, 1.0, 0.0)]) :-
    frame_with_walls([wall_segment(1.0, 2.0, 3.0, 4.0), wall_segment(0.0, 0.0, 1.0, 0.0)]),
    findall(I-(X1, Y1, X2, Y2), frame_wall_segment(I, X1, Y1, X2, Y2), Ws).
test(frame_without_walls, Ws == []) :-
    table1_frame,
    findall(I, frame_wall_segment(I, _, _, _, _), Ws).
test(bad_wall_segment, [error(domain_error(wall_segment, wall(1.0, 2.0)))]) :-
    frame_with_walls([wall(1.0, 2.0)]).
test(bad_wall_number, [error(type_error(number, x))]) :-
    frame_with_walls([wall_segment(1.0, 2.0, x, 4.0)]).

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
% The frame is the thread's own: another thread sees none, and its own frame is not ours.
test(thread_local, Seen-P == none-'in-room') :-
    table1_frame,
    thread_create(( frame_loaded
                  ->  thread_exit(seen)
                  ;   set_frame(frame([], 'in-door', robot(0.0, 0.0, 0.0), goal(1.0, 0.0),
                                      odometry(0.0, 0.0))),
                      thread_exit(none)
                  ),
                  Id),
    thread_join(Id, exited(Seen)),
    place(P).
test(cleared, fail) :-
    table1_frame,
    clear_frame,
    frame_loaded.

:- end_tests(frame).

:- begin_tests(rstate_key, [cleanup(clear_frame)]).

% With every element kind in the key (setting key_elements) ...
test(full_key, [ setup(key_elements([doors, walls, corners, obstacles])),
                 cleanup(default_key_elements),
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
% ... and by default, where the doors and the walls and obstacles at hit distance make
% the key (Table 1 has nothing at hit distance).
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
% rstate_key/3 takes the key as a value: the full key of Table 1 whatever the setting ...
test(key_passed, K == ( place('in-room'),
                        doors_detected([[front, close]]),
                        walls_detected([ [front, far, small], [front, near, medium],
                                         ['left-front', near, medium],
                                         ['left-front', near, small],
                                         ['right-front', close, medium] ]),
                        corners_detected([]),
                        obstacles_detected([]),
                        goal_position(['right-front', far]),
                        goal_reached(false) )) :-
    table1_frame,
    rstate(S),
    rstate_key([doors, walls], S, K).
% A specification with orientations keeps only the elements in them: of Table 2's walls,
% 'walls@near:front' keeps the two in front within 4 m (not the far one in front, nor the
% ones to the front left and right), and a second entry adds the close one to the front
% right.
test(key_by_orientation, [K1, K2] == [ [[front, near, medium]],
                                       [[front, near, medium], ['right-front', close, medium]] ]) :-
    table1_frame,
    rstate(S),
    rstate_key([doors, 'walls@near:front'], S, Key1),
    rstate_key([doors, 'walls@near:front', 'walls@close:right-front+left'], S, Key2),
    Key1 = (_, _, walls_detected(K1), _, _, _, _),
    Key2 = (_, _, walls_detected(K2), _, _, _, _).
test(key_orientation_bad, [error(domain_error(key_element_spec, 'walls@close:ahead'))]) :-
    checked_key_elements(['walls@close:ahead'], _).
% ... and rstate_key/2 is rstate_key/3 on the setting.
test(key_of_the_setting, K2 == K3) :-
    table1_frame,
    rstate(S),
    rstate_key(S, K2),
    setting(rstate:key_elements, Kinds),
    rstate_key(Kinds, S, K3).
test(key_not_a_list, [error(type_error(list, doors))]) :-
    table1_frame,
    rstate(S),
    rstate_key(doors, S, _).
test(checked_key_elements, Kinds == [doors, 'walls@hit']) :-
    checked_key_elements([doors, "walls@hit"], Kinds).
test(checked_key_elements_bad, [error(domain_error(key_element_spec, "walls@touching"))]) :-
    checked_key_elements([doors, "walls@touching"], _).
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
                      cleanup(default_key_elements),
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

% A wall the robot touches (0.28 m ahead) splits the r-state; the same wall 2 m away does not.
test(contact_wall_in_key, K == [[front, hit, small]]) :-
    frame_of([landmark(0.28, 0.0, 1.0, w), landmark(2.0, 60.0, 1.0, w)]),
    rstate(S),
    rstate_key(S, (_, _, walls_detected(K), _, _, _, _)).
test(contact_wall_splits) :-
    frame_of([landmark(0.28, 0.0, 1.0, w)]),
    rstate(S1),
    frame_of([landmark(0.9, 0.0, 1.0, w)]),
    rstate(S2),
    \+ same_rstate(S1, S2).
% Kind@Distance keeps the elements at that class or closer.
test(close_obstacles, [ setup(key_elements([doors, 'obstacles@close'])),
                        cleanup(default_key_elements),
                        K == [[front, close], [left, hit]] ]) :-
    frame_of([ landmark(0.2, 90.0, 0.0, o), landmark(1.2, 0.0, 0.0, o),
               landmark(3.0, 0.0, 0.0, o), landmark(0.25, 0.0, 1.0, w) ]),
    rstate(S),
    rstate_key(S, (_, _, walls_detected([]), _, obstacles_detected(K), _, _)).
test(spec_kind, [Kind-Limit == walls-far]) :-
    key_element_spec(walls, Kind, Limit).
test(spec_limited, [Kind-Limit == corners-near]) :-
    key_element_spec('corners@near', Kind, Limit).
test(spec_generate, [Spec == 'doors@hit']) :-
    key_element_spec(Spec, doors, hit).
test(spec_bad_kind, fail) :-
    key_element_spec('chairs@hit', _, _).
test(spec_bad_limit, fail) :-
    key_element_spec('walls@touching', _, _).
test(spec_too_many, fail) :-
    key_element_spec('walls@hit@close', _, _).
key_elements(Kinds) :-
    set_setting(rstate:key_elements, Kinds).

default_key_elements :-
    key_elements([doors, 'walls@hit', 'obstacles@hit']).

:- end_tests(rstate_key).
