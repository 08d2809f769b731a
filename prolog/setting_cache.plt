:- use_module(setting_cache).
:- use_module(rstate).
:- use_module(library(settings), [setting/2, set_setting/2, restore_setting/1]).

:- begin_tests(setting_cache, [cleanup(restore_setting(rstate:goal_reached_radius))]).

test(as_setting, Cached == Read) :-
    setting(rstate:goal_reached_radius, Read),
    cached_setting(rstate:goal_reached_radius, Cached).
% A changed setting is read again, and so is one restored to its default.
test(follows_changes, [Values == [0.5, 1.25, 0.5]]) :-
    cached_setting(rstate:goal_reached_radius, V0),
    set_setting(rstate:goal_reached_radius, 1.25),
    cached_setting(rstate:goal_reached_radius, V1),
    restore_setting(rstate:goal_reached_radius),
    cached_setting(rstate:goal_reached_radius, V2),
    Values = [V0, V1, V2].
test(unknown, [error(existence_error(setting, rstate:nothing_such))]) :-
    cached_setting(rstate:nothing_such, _).

:- end_tests(setting_cache).
