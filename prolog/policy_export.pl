:- module(policy_export,
          [ policy_rules_text/4,        % +Items, +Omit, -Texts, -Predicates
            key_description/3           % +Key, +Omit, -Description
          ]).
:- use_module(library(error), [must_be/2]).
:- use_module(library(apply), [maplist/3, maplist/4, exclude/3]).
:- use_module(library(lists), [append/2]).
:- use_module(tsrrlca_bridge, [key_py/2]).

/** <module> Writing a learned policy as readable Prolog rules

A policy learned by rQ-learning chooses one r-action in each r-state.  Written as Prolog,
each r-state becomes one rule: the head is the chosen r-action and its Q-value, the body
the r-state's description in the paper's words, i.e. the conjunction of its key
(rstate_key/2), without the element predicates that the key leaves out:

```
?- key_py(Key, -('in-corridor', [[front, close]], [], [], [], front, far, false)),
   key_description(Key, [walls_detected, corners_detected, obstacles_detected], D).
D = (place('in-corridor'), doors_detected([[front, close]]),
     goal_position([front, far]), goal_reached(false)).
```

policy_rules_text/4 lays such rules out with portray_clause/1, for the Python side
(`tsrrlca.learning.export`) to put into a policy file.
*/

%!  policy_rules_text(+Items, +Omit, -Texts, -Predicates) is det.
%
%   Texts are the rules `policy(go(Go), turn(Turn), Q) :- Description.` of Items, a list
%   of `-(PyKey, Go, Turn, Q)` (PyKey a key in its Python shape, see tsrrlca_bridge), each
%   as portray_clause/1 writes it.  Omit lists the predicate names left out of the
%   descriptions.  Predicates are the names (sorted, each once) of the predicates the
%   descriptions use.
%
%   @error domain_error(py_key, PyKey) if an item's key has the wrong shape.

policy_rules_text(Items, Omit, Texts, Predicates) :-
    must_be(list, Items),
    must_be(list(atom), Omit),
    maplist(rule_text(Omit), Items, Texts, NameLists),
    append(NameLists, Names),
    sort(Names, Predicates).

rule_text(Omit, -(PyKey, Go, Turn, Q), Text, Names) :-
    (   key_py(Key, PyKey)
    ->  true
    ;   must_be(ground, PyKey),
        throw(error(domain_error(py_key, PyKey), _))
    ),
    key_description(Key, Omit, Description),
    conjuncts(Description, Parts),
    maplist(part_name, Parts, Names),
    with_output_to(string(Text),
                   portray_clause((policy(go(Go), turn(Turn), Q) :- Description))).

part_name(Part, Name) :-
    functor(Part, Name, _).

%!  key_description(+Key, +Omit, -Description) is det.
%
%   Description is the conjunction of the predicates of the r-state key Key, in their
%   order, except those whose names are in Omit.

key_description(Key, Omit, Description) :-
    conjuncts(Key, Parts0),
    exclude(omitted(Omit), Parts0, Parts),
    conjunction(Parts, Description).

omitted(Omit, Part) :-
    functor(Part, Name, _),
    memberchk(Name, Omit).

conjuncts((A, B), [A|Parts]) :-
    !,
    conjuncts(B, Parts).
conjuncts(A, [A]).

conjunction([], true).
conjunction([A], A) :-
    !.
conjunction([A|Parts], (A, Rest)) :-
    conjunction(Parts, Rest).
