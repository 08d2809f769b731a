:- module(console,
          [ console_start/0,
            console_start/1             % +Argv
          ]).
:- use_module(library(error), [must_be/2, domain_error/2]).
:- use_module(trace_db, [trace_db_open/2, trace_db_size/1]).

/** <module> Start-up of the `tsrrlca console` toplevel

`tsrrlca console [--db DIR] [--policy FILE]` runs

```
swipl prolog/tsrrlca.pl prolog/console.pl -g console:console_start -- [--db DIR] [--policy FILE]
```

so that the toplevel has every predicate of the relational layer (module `tsrrlca`), the
trace DB in DIR open (module `trace_db`) and, when given, a policy file consulted into
`user`.  The toplevel is SWI-Prolog's own; `halt.` or end of input leaves it.
*/

%!  console_start is det.
%!  console_start(+Argv) is det.
%
%   Open the DB and consult the policy named by Argv (default: the `argv` flag, the
%   arguments after `--`): `--db DIR` and `--policy FILE`.  Prints one line saying what
%   was loaded, and makes the toplevel print answers in full (r-states are long) and
%   leave out variables whose names start with `_`.
%
%   @error domain_error(console_argument, Arg) for anything else in Argv.

console_start :-
    current_prolog_flag(argv, Argv),
    console_start(Argv).

console_start(Argv) :-
    must_be(list, Argv),
    console_options(Argv, Options),
    set_prolog_flag(answer_write_options,
                    [quoted(true), portray(true), max_depth(0), spacing(next_argument)]),
    set_prolog_flag(toplevel_print_anon, false),
    (   memberchk(db(Dir), Options)
    ->  trace_db_open(Dir, _Recovery),
        trace_db_size(Count),
        format("trace DB ~w: ~D registers~n", [Dir, Count])
    ;   format("no trace DB (give --db DIR)~n")
    ),
    (   memberchk(policy(File), Options)
    ->  consult(user:File),
        format("policy ~w consulted~n", [File])
    ;   true
    ).

console_options([], []).
console_options(['--db', Dir|Argv], [db(Dir)|Options]) :-
    !,
    console_options(Argv, Options).
console_options(['--policy', File|Argv], [policy(File)|Options]) :-
    !,
    console_options(Argv, Options).
console_options([Arg|_], _) :-
    domain_error(console_argument, Arg).
