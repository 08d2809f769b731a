:- use_module(discretization).
:- use_module(library(settings), [setting/2, set_setting/2]).
:- use_module(library(apply), [maplist/3]).

:- begin_tests(orientation).

% The paper's sectors, with boundaries on the side nearer straight ahead.
test(front, O == front) :- orientation(0.0, O).
test(front_left_edge, O == front) :- orientation(22.5, O).
test(front_right_edge, O == front) :- orientation(-22.5, O).
test(corner_of_table_2, O == front) :- orientation(22.33, O).
test(left_front, O == 'left-front') :- orientation(22.51, O).
test(left_front_edge, O == 'left-front') :- orientation(67.5, O).
test(left, O == left) :- orientation(90.0, O).
test(left_edge, O == left) :- orientation(112.5, O).
test(left_back, O == 'left-back') :- orientation(150.0, O).
test(left_back_edge, O == 'left-back') :- orientation(157.5, O).
test(back_left, O == back) :- orientation(170.0, O).
test(back_right, O == back) :- orientation(-170.0, O).
test(back_exact, O == back) :- orientation(180.0, O).
test(right_back_edge, O == 'right-back') :- orientation(-157.5, O).
test(right_back, O == 'right-back') :- orientation(-150.0, O).
test(right_edge, O == right) :- orientation(-112.5, O).
test(right, O == right) :- orientation(-90.0, O).
test(right_front_edge, O == 'right-front') :- orientation(-67.5, O).
test(right_front, O == 'right-front') :- orientation(-35.7, O).
test(wrapped, O == 'right-front') :- orientation(320.0, O).
test(integer, O == left) :- orientation(90, O).
test(type, [error(type_error(number, ahead))]) :- orientation(ahead, _).
test(unbound, [error(instantiation_error)]) :- orientation(_, _).

% Mirror symmetry: -A is the mirror sector of A, for every degree and half degree.
test(symmetric) :-
    forall(between(-360, 360, Half),
           ( A is Half/2,
             B is -A,
             orientation(A, OA),
             orientation(B, OB),
             mirror(OA, OB)
           )).

mirror(front, front).
mirror(back, back).
mirror('left-front', 'right-front').
mirror('right-front', 'left-front').
mirror(left, right).
mirror(right, left).
mirror('left-back', 'right-back').
mirror('right-back', 'left-back').

:- end_tests(orientation).

:- begin_tests(wrap_degrees).

test(inside, A == 10.0) :- wrap_degrees(10, A).
test(half_turn, A == 180.0) :- wrap_degrees(-180.0, A).
test(half_turn_positive, A == 180.0) :- wrap_degrees(180.0, A).
test(over, A =:= -170.0) :- wrap_degrees(190.0, A).
test(many_turns, A =:= 30.0) :- wrap_degrees(750.0, A).
test(negative, A =:= 170.0) :- wrap_degrees(-190.0, A).

:- end_tests(wrap_degrees).

:- begin_tests(distance_description).

test(zero, D == hit) :- distance_description(0.0, D).
test(hit_edge, D == hit) :- distance_description(0.3, D).
test(close, D == close) :- distance_description(0.31, D).
test(close_edge, D == close) :- distance_description(1.5, D).
test(near, D == near) :- distance_description(1.62, D).
test(near_edge, D == near) :- distance_description(4.0, D).
test(far, D == far) :- distance_description(4.62, D).
test(type, [error(type_error(number, "1"))]) :- distance_description("1", _).

:- end_tests(distance_description).

:- begin_tests(wall_length).

test(not_a_wall, [fail]) :- wall_length(0.149, _).
test(shortest_wall, L == small) :- wall_length(0.15, L).
test(small_edge, L == small) :- wall_length(1.5, L).
test(medium, L == medium) :- wall_length(1.51, L).
test(medium_edge, L == medium) :- wall_length(4.0, L).
test(large, L == large) :- wall_length(4.01, L).

:- end_tests(wall_length).

:- begin_tests(go_description).

test(front, G == front) :- go_description(0.48, G).
test(back, G == back) :- go_description(-0.5, G).
test(nil, G == nil) :- go_description(0.0, G).
test(nil_edge, G == nil) :- go_description(0.1, G).
test(nil_edge_back, G == nil) :- go_description(-0.1, G).
test(front_just_over, G == front) :- go_description(0.1000001, G).

:- end_tests(go_description).

:- begin_tests(turn_description).

% The paper's table outside the dead band.
test(slight_right, T == 'slight-right') :- turn_description(-20.0, T).
test(right_edge, T == right) :- turn_description(-45.0, T).
test(right, T == right) :- turn_description(-92.0, T).
test(far_right_edge, T == 'far-right') :- turn_description(-135.0, T).
test(slight_left, T == 'slight-left') :- turn_description(44.9, T).
test(left_edge, T == left) :- turn_description(45.0, T).
test(left, T == left) :- turn_description(87.5, T).
test(far_left_edge, T == 'far-left') :- turn_description(135.0, T).
% The dead band (5 degrees by default), bounds included.
test(nil, T == nil) :- turn_description(0.0, T).
test(nil_band, T == nil) :- turn_description(-5.0, T).
test(out_of_band, T == 'slight-left') :- turn_description(5.01, T).
% With the band at 0 the paper's nil (exactly 0 degrees) is back.
test(paper_nil, [Ts == [nil, 'slight-left', 'slight-right'], cleanup(set_setting(discretization:turn_nil_band, Band))]) :-
    setting(discretization:turn_nil_band, Band),
    set_setting(discretization:turn_nil_band, 0.0),
    maplist(turn_description, [0.0, 0.5, -0.5], Ts).
test(band_range, [error(type_error(_, _)), cleanup(set_setting(discretization:turn_nil_band, Band))]) :-
    setting(discretization:turn_nil_band, Band),
    set_setting(discretization:turn_nil_band, 90.0).

:- end_tests(turn_description).

:- begin_tests(round_value).

test(two_decimals, R == -12.57) :- round_value(-12.5700000001, R).
test(float_result, R == 2.0) :- round_value(2, R).
test(half_away_from_zero, R == 0.13) :- round_value(0.125, R).
test(negative_half, R == -0.13) :- round_value(-0.125, R).
test(no_negative_zero, R == 0.0) :- round_value(-0.001, R).

:- end_tests(round_value).

% point_description/3 is orientation/2, distance_description/2 and round_value/2 at once,
% on the class boundaries, integers, angles to be wrapped and halfway roundings.
:- begin_tests(point_description).

test(as_its_parts, Differences == []) :-
    Angles = [-540.0, -180.0, -157.5, -112.5, -67.5, -22.5, -0.0, 0, 0.125, 22.5, 67.5,
              112.5, 157.5, 157.6, 180.0, 180, 359.99, 725.3],
    Distances = [0, 0.0, 0.3, 0.300001, 1.5, 4.0, 4.005, 12],
    findall(A-D-Got-Expected,
            ( member(A, Angles),
              member(D, Distances),
              point_description(A, D, Got),
              orientation(A, O),
              distance_description(D, C),
              round_value(A, AR),
              round_value(D, DR),
              Expected = [O, C, AR, DR],
              Got \== Expected
            ),
            Differences).
test(not_a_number, [error(type_error(number, far))]) :-
    point_description(0.0, far, _).

:- end_tests(point_description).
