:- module(setting_cache,
          [ cached_setting/2            % :Name, -Value
          ]).
:- use_module(library(settings), [setting/2]).
:- use_module(library(broadcast), [listen/2]).

/** <module> Settings read for every frame, remembered until one changes

The r-state of one frame reads seven settings (the door widths and jamb rules, the goal
radius, the nil bands of go and turn); setting/2 evaluates a setting's default each time
it is asked while the setting keeps its default, which cost a tenth of a frame.
cached_setting/2 gives the value setting/2 gives, remembered from the first time it is
asked until library(settings) broadcasts a change of any setting (set_setting/2,
restore_setting/1 and load_settings/1 all broadcast `settings(changed(Name, Old, New))`).

```
?- cached_setting(rstate:goal_reached_radius, R).
R = 0.5.
```
*/

:- meta_predicate cached_setting(:, -).

:- dynamic known/3.                             % Name, Module, Value

%!  cached_setting(:Name, -Value) is det.
%
%   Value is setting(Name, Value) (library(settings)), read once and remembered until a
%   setting changes.
%
%   @error existence_error(setting, Name) as setting/2.

cached_setting(Module:Name, Value) :-
    (   known(Name, Module, Value0)
    ->  Value = Value0
    ;   with_mutex(setting_cache,
                   ( setting(Module:Name, Value0),
                     assertz(known(Name, Module, Value0))
                   )),
        Value = Value0
    ).

%   A change may come from any thread; the mutex keeps a value read before it from being
%   remembered after it.
forget_settings :-
    with_mutex(setting_cache, retractall(known(_, _, _))).

:- listen(settings(changed(_, _, _)), forget_settings).
