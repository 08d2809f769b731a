:- use_module(trace_db).
:- use_module(rstate, [rstate_key/2, rstate_key_hash/2, same_rstate/2]).
:- use_module(library(filesex), [delete_directory_and_contents/1, directory_file_path/3,
                                 copy_file/2]).
:- use_module(library(settings), [setting/2, set_setting/2]).
:- use_module(library(lists), [nth0/3, nextto/3]).
:- use_module(library(apply), [maplist/3]).
:- use_module(library(aggregate), [aggregate_all/3]).
:- use_module(library(readutil), [read_file_to_string/3]).

% A valid r-state numbered N: its doors spell N in base 32 over the 32 nominal
% [Orientation, Distance] pairs, so different N give different keys (doors are part of the
% key by default).
numbered_rstate(N, ( place('in-room'),
                     doors_detected(Doors),
                     walls_detected([[front, near, small, 1.0, 2.0]]),
                     corners_detected([]),
                     obstacles_detected([]),
                     goal_position([front, far]),
                     goal_reached(false)
                   )) :-
    digits32(N, Digits),
    maplist(door, Digits, Doors).

digits32(N, [D]) :-
    N < 32,
    !,
    D = N.
digits32(N, [D|Ds]) :-
    D is N mod 32,
    M is N // 32,
    digits32(M, Ds).

door(Digit, [Orientation, Distance, 0.0, 1.0]) :-
    O is Digit // 4,
    D is Digit mod 4,
    nth0(O, [front, 'left-front', left, 'left-back', back, 'right-back', right,
             'right-front'], Orientation),
    nth0(D, [hit, close, near, far], Distance).

action(N, (go(front, 0.5), turn(nil, Turn))) :-
    Turn is float(N mod 5).

fresh_db(Dir) :-
    tmp_file(trace_db, Dir),
    trace_db_open(Dir).

drop_db(Dir) :-
    trace_db_close,
    delete_directory_and_contents(Dir).

add_numbered(Trace, N) :-
    numbered_rstate(N, S),
    action(N, A),
    trace_db_add(S, A, Trace, N).

:- begin_tests(trace_db).

% Each test has a fresh DB in a temporary directory.

test(add_and_find, [Frames == [3, 7], setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    numbered_rstate(1, S),
    action(0, A),
    trace_db_add(S, A, t1, 3),
    trace_db_add(S, A, t2, 7),
    add_numbered(t1, 2),
    rstate_key(S, K),
    findall(F, trace_db_register(K, _, _, _, F), Frames).
test(ractions, [Counts == [(go(front), turn(nil))-2], setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    numbered_rstate(1, S),
    action(0, A),
    trace_db_add(S, A, t1, 3),
    trace_db_add(S, A, t2, 7),
    rstate_key(S, K),
    trace_db_ractions(K, Counts).
test(unknown_rstate, [Rs == [], setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    numbered_rstate(5, S),
    rstate_key(S, K),
    trace_db_registers(K, Rs).
test(duplicate, [error(tsrrlca_db(duplicate_register(t1, 4))), setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    add_numbered(t1, 4),
    add_numbered(t1, 4).
test(all_or_nothing, [Size == 0, setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    numbered_rstate(1, S),
    action(0, A),
    catch(trace_db_add_all([ register(S, A, t1, 1),
                             register(S, A, t1, 2),
                             register(S, A, t1, 1)
                           ]),
          error(tsrrlca_db(duplicate_register(t1, 1)), _),
          true),
    trace_db_size(Size).
test(bad_rstate, [error(domain_error(rstate, foo)), setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    trace_db_add(foo, (go(nil, 0.0), turn(nil, 0.0)), t1, 0).
test(remove_trace, [Size == 1, setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    add_numbered(t1, 1),
    add_numbered(t1, 2),
    add_numbered(t2, 3),
    trace_db_remove_trace(t1),
    trace_db_size(Size).
test(distinct_rstates, [Ns == 2, setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    numbered_rstate(1, S),
    action(0, A),
    trace_db_add(S, A, t1, 0),
    trace_db_add(S, A, t1, 1),
    add_numbered(t1, 2),
    aggregate_all(count, trace_db_rstate(_), Ns).
% Reopening loads what was written.
test(persists, [Size == 3, setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    add_numbered(t1, 1),
    add_numbered(t1, 2),
    add_numbered(t1, 3),
    trace_db_close,
    trace_db_open(Dir),
    trace_db_size(Size).
test(one_db_per_process, [error(tsrrlca_db(already_open(_))), setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    tmp_file(other_db, Other),
    trace_db_open(Other).

% Keys with the same term_hash/2 stay apart: find two, store both, look each up.
test(hash_collision, [Found1-Found2 == [t1]-[t2], setup(fresh_db(Dir)), cleanup(drop_db(Dir))]) :-
    colliding_keys(S1, S2),
    action(0, A),
    trace_db_add(S1, A, t1, 0),
    trace_db_add(S2, A, t2, 0),
    rstate_key(S1, K1),
    rstate_key(S2, K2),
    rstate_key_hash(K1, H),
    rstate_key_hash(K2, H),
    findall(T, trace_db_register(K1, _, _, T, _), Found1),
    findall(T, trace_db_register(K2, _, _, T, _), Found2).

:- end_tests(trace_db).

colliding_keys(S1, S2) :-
    findall(H-N,
            ( between(0, 40000, N),
              numbered_rstate(N, S),
              rstate_key(S, K),
              rstate_key_hash(K, H)
            ),
            Pairs),
    msort(Pairs, Sorted),
    nextto(H-N1, H-N2, Sorted),
    numbered_rstate(N1, S1),
    numbered_rstate(N2, S2),
    \+ same_rstate(S1, S2),
    !.

journal(Dir, Journal) :-
    directory_file_path(Dir, 'trace_db.journal', Journal).

append_text(File, Text) :-
    setup_call_cleanup(open(File, append, Out),
                       write(Out, Text),
                       close(Out)).

written_db(Dir, Journal) :-
    fresh_db(Dir),
    add_numbered(t1, 1),
    add_numbered(t1, 2),
    trace_db_close,
    journal(Dir, Journal).

:- begin_tests(journal).

% Each test starts from a closed DB of two registers (journal lines 1 to 4: created/1,
% key_elements/1, the registers).

% A write cut short by a crash: the partial last line goes, the complete ones stay.
test(half_written_line, [Recovery-Size == cut(31)-2, setup(written_db(Dir, Journal)), cleanup(drop_db(Dir))]) :-
    append_text(Journal, 'assert(register(1234'),
    append_text(Journal, ',(place(\'in'),
    trace_db_open(Dir, Recovery),
    trace_db_size(Size).
test(recovered_file_ends_in_newline, [true(sub_string(Text, _, 1, 0, "\n")), setup(written_db(Dir, Journal)), cleanup(drop_db(Dir))]) :-
    append_text(Journal, 'assert(regi'),
    trace_db_open(Dir, _),
    trace_db_close,
    read_file_to_string(Journal, Text, []).
test(garbage_line, [ error(tsrrlca_db(corrupt_journal(Journal, 5, syntax_error(_)))),
                     setup(written_db(Dir, Journal)), cleanup(drop_db(Dir))
                   ]) :-
    append_text(Journal, 'assert(register(1, ]x)).\n'),
    trace_db_open(Dir).
test(foreign_term, [ error(tsrrlca_db(corrupt_journal(Journal, 5, unexpected_term(hello(world))))),
                     setup(written_db(Dir, Journal)), cleanup(drop_db(Dir))
                   ]) :-
    append_text(Journal, 'hello(world).\n'),
    trace_db_open(Dir).
test(wrong_hash, [ error(tsrrlca_db(corrupt_journal(Journal, 5, hash_mismatch))),
                   setup(written_db(Dir, Journal)), cleanup(drop_db(Dir))
                 ]) :-
    numbered_rstate(9, S),
    rstate_key(S, K),
    action(9, A),
    format(string(Line), '~q.~n', [assert(register(1, K, S, A, t1, 9))]),
    append_text(Journal, Line),
    trace_db_open(Dir).
% After a rejected journal nothing is loaded and the DB is not open.
test(nothing_half_loaded, [ Opened-Size == none-0,
                            setup(written_db(Dir, Journal)), cleanup(drop_db(Dir))
                          ]) :-
    append_text(Journal, 'hello(world).\n'),
    catch(trace_db_open(Dir), error(tsrrlca_db(_), _), true),
    (   trace_db_opened(_)
    ->  Opened = open
    ;   Opened = none
    ),
    trace_db_size(Size).

:- end_tests(journal).

% The journal records the key its registers were made with, and opening checks it.
keyed_db(Dir) :-
    fresh_db(Dir),
    add_numbered(t1, 1),
    trace_db_close.

with_key(Kinds, Goal) :-
    setting(rstate:key_elements, Old),
    setup_call_cleanup(set_setting(rstate:key_elements, Kinds),
                       Goal,
                       set_setting(rstate:key_elements, Old)).

:- begin_tests(key).

test(recorded, [Kinds == [doors, 'walls@hit', 'obstacles@hit'], setup(keyed_db(Dir)), cleanup(delete_directory_and_contents(Dir))]) :-
    trace_db_stored_key(Dir, Kinds).
test(other_key_refused, [ error(tsrrlca_db(key_mismatch(_, [doors, 'walls@hit', 'obstacles@hit'], [doors]))),
                          setup(keyed_db(Dir)), cleanup(delete_directory_and_contents(Dir))
                        ]) :-
    with_key([doors], trace_db_open(Dir)).
test(refused_open_releases, [Size == 1, setup(keyed_db(Dir)), cleanup(drop_db(Dir))]) :-
    catch(with_key([doors], trace_db_open(Dir)), error(tsrrlca_db(key_mismatch(_, _, _)), _), true),
    \+ trace_db_opened(_),
    trace_db_open(Dir),
    trace_db_size(Size).

% The key as a value: trace_db_open/3 is given it, whatever the setting holds.
test(given_key_recorded, [ Stored-Walls == [doors, walls]-[[front, near, small]],
                           setup(tmp_file(trace_db, Dir)), cleanup(drop_db(Dir)) ]) :-
    trace_db_open(Dir, [doors, "walls"], _),        % the setting keys on no far wall
    numbered_rstate(0, S),
    action(0, A),
    trace_db_add(S, A, t, 0),
    trace_db_register(Key, _, _, t, 0),
    Key = (_, _, walls_detected(Walls), _, _, _, _),
    trace_db_stored_key(Dir, Stored).
test(given_key_refuses_other, [ error(tsrrlca_db(key_mismatch(_, [doors, 'walls@hit', 'obstacles@hit'], ['doors@close']))),
                                setup(keyed_db(Dir)), cleanup(delete_directory_and_contents(Dir)) ]) :-
    trace_db_open(Dir, ["doors@close"], _).
test(given_key_bad_spec, [ error(domain_error(key_element_spec, chairs)),
                           setup(tmp_file(trace_db, Dir)) ]) :-
    trace_db_open(Dir, [doors, chairs], _).
test(given_key_opens_without_the_setting, [ Size == 1, setup(keyed_db(Dir)), cleanup(drop_db(Dir)) ]) :-
    with_key([doors], trace_db_open(Dir, [doors, 'walls@hit', 'obstacles@hit'], _)),
    trace_db_size(Size).

:- end_tests(key).

% A DB large enough for a snapshot (the flag lowered to 4): reopening reads it and the
% journal lines after it, and gives the DB the journal alone gives.
with_snapshots(Goal) :-
    current_prolog_flag(trace_db_snapshot_registers, Old),
    setup_call_cleanup(set_prolog_flag(trace_db_snapshot_registers, 4),
                       Goal,
                       set_prolog_flag(trace_db_snapshot_registers, Old)).

db_state(state(Size, Keys, Counts, Traces, Frames)) :-
    trace_db_size(Size),
    findall(K, trace_db_rstate(K), Keys),
    findall(C, ( member(K, Keys), trace_db_ractions(K, C) ), Counts),
    trace_db_trace_sizes(Traces),
    findall(T-F, trace_db_register(_, _, _, T, F), Frames).

snapshot_file(Dir, File) :-
    directory_file_path(Dir, 'trace_db.snapshot', File).

:- begin_tests(snapshot).

test(reopened_the_same, [ true(Before-After-Exists == Rebuilt-Rebuilt-true),
                          setup(fresh_db(Dir)), cleanup(drop_db(Dir))
                        ]) :-
    with_snapshots(( forall(between(1, 6, N), add_numbered(t1, N)),
                     trace_db_close,
                     snapshot_file(Dir, File),
                     ( exists_file(File) -> Exists = true ; Exists = false ),
                     trace_db_open(Dir),
                     add_numbered(t2, 7),
                     numbered_rstate(1, S), action(1, A), trace_db_add(S, A, t2, 8),
                     trace_db_remove_trace(t1),
                     add_numbered(t3, 9),
                     db_state(Before),
                     trace_db_close,
                     trace_db_open(Dir),
                     db_state(After),
                     trace_db_close,
                     delete_file(File)
                   )),
    trace_db_open(Dir),
    db_state(Rebuilt).
test(another_journals_snapshot_ignored, [ State == Expected,
                                          setup(fresh_db(Dir)), cleanup(drop_db(Dir))
                                        ]) :-
    with_snapshots(( forall(between(1, 6, N), add_numbered(t1, N)),
                     trace_db_close,
                     tmp_file(other_db, Other),
                     trace_db_open(Other),
                     forall(between(1, 5, N), add_numbered(t9, N)),
                     db_state(Expected),
                     trace_db_close,
                     snapshot_file(Dir, Mine),
                     snapshot_file(Other, Theirs),
                     copy_file(Mine, Theirs),
                     trace_db_open(Other),
                     db_state(State),
                     trace_db_close,
                     delete_directory_and_contents(Other),
                     trace_db_open(Dir)
                   )).

:- end_tests(snapshot).
