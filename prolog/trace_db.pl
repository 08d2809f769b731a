:- module(trace_db,
          [ trace_db_open/1,            % +Dir
            trace_db_open/2,            % +Dir, -Recovery
            trace_db_close/0,
            trace_db_opened/1,          % ?Dir
            trace_db_add/4,             % +RState, +RAction, +Trace, +Frame
            trace_db_add_all/1,         % +Registers
            trace_db_register/5,        % ?Key, ?RState, ?RAction, ?Trace, ?Frame
            trace_db_registers/2,       % +Key, -Registers
            trace_db_ractions/2,        % +Key, -Counts
            trace_db_rstate/1,          % ?Key
            trace_db_size/1,            % -Count
            trace_db_remove_trace/1     % +Trace
          ]).
:- use_module(library(error), [must_be/2]).
:- use_module(library(lists), [clumped/2, member/2, nextto/3]).
:- use_module(library(apply), [maplist/2, maplist/3]).
:- use_module(library(persistency),
              [ (persistent)/1,
                db_attach/2,
                db_detach/0,
                op(1150, fx, (persistent))
              ]).
:- use_module(library(filesex), [make_directory_path/1, directory_file_path/3]).
:- use_module(library(readutil), [read_line_to_string/2]).
:- use_module(library(solution_sequences), [distinct/2]).
:- use_module(rstate, [rstate_key/2, rstate_key_hash/2, raction_key/2]).

/** <module> The trace DB: r-state/r-action registers of the demonstrations

Behavioural cloning (Algorithm 1 of the paper) turns every frame of every trace into a
*register*: the r-state, the r-action (both with their numeric values, as rstate/1 and
raction/1 give them), the trace it came from and the frame number.  Stage 1 asks the DB
which r-actions were demonstrated in an r-state; stage 2 asks for all registers of an
r-state.

The registers of one r-state are found in time independent of the size of the DB: each
register stores term_hash/2 of its r-state's key (rstate_key/2) as its first argument,
which SWI-Prolog indexes; the key itself is stored too and compared with ==/2, so hash
collisions cannot mix r-states.

The DB lives in a directory:

  - `trace_db.journal`: the library(persistency) journal, one term per line, flushed after
    every write (a process killed with SIGKILL loses nothing it has written);
  - `lock`: held (an exclusive lock on the open file, released when the process ends)
    while a process has the DB open, and holding that process's id.  A second process
    gets an error naming it.

Opening checks the whole journal before loading it, so a bad journal never half-loads.  A
last line without its newline is kept (the newline added) when it is a complete entry, and
cut off when it is not (a write cut short by a crash), with a warning saying which; any other
damage raises `tsrrlca_db(corrupt_journal(File, Line, Reason))`.

```
?- trace_db_open('/tmp/db'),
   trace_db_add(RState, RAction, nav01, 17),
   rstate_key(RState, Key),
   trace_db_ractions(Key, Counts).
Counts = [(go(nil), turn(right))-1].
```
*/

:- persistent
    register(hash:nonneg,
             key:ground,
             rstate:ground,
             raction:ground,
             trace:atom,
             frame:nonneg).

:- dynamic
    opened/3.                           % Dir, Journal, LockStream

:- multifile
    prolog:error_message//1,
    prolog:message//1.

%!  trace_db_open(+Dir) is det.
%!  trace_db_open(+Dir, -Recovery) is det.
%
%   Open (creating it if needed) the trace DB in directory Dir.  Recovery is `none`,
%   `cut(Bytes)` if a half-written last line of Bytes bytes was removed from the journal, or
%   `newline(Line)` if its complete last line Line lacked its newline and was given one.
%   Opening the DB that is already open does nothing.
%
%   @error tsrrlca_db(locked(Dir, Pid)) if another process has the DB open.
%   @error tsrrlca_db(corrupt_journal(File, Line, Reason)) if the journal is damaged.
%   @error tsrrlca_db(already_open(OtherDir)) if another DB is open in this process.

trace_db_open(Dir) :-
    trace_db_open(Dir, _Recovery).

trace_db_open(Dir0, Recovery) :-
    must_be(text, Dir0),
    make_directory_path(Dir0),
    absolute_file_name(Dir0, Dir, [file_type(directory)]),
    (   opened(Open, _, _)
    ->  (   Open == Dir
        ->  Recovery = none
        ;   throw(error(tsrrlca_db(already_open(Open)), _))
        )
    ;   open_db(Dir, Recovery)
    ).

open_db(Dir, Recovery) :-
    directory_file_path(Dir, 'trace_db.journal', Journal),
    lock_db(Dir, Lock),
    catch(load_journal(Journal, Recovery),
          Error,
          ( close(Lock),
            throw(Error)
          )),
    assertz(opened(Dir, Journal, Lock)).

load_journal(Journal, Recovery) :-
    cut_partial_line(Journal, Recovery),
    check_journal(Journal),
    db_attach(Journal, [sync(flush)]).

lock_db(Dir, Lock) :-
    directory_file_path(Dir, lock, LockFile),
    catch(open(LockFile, update, Lock, [lock(write), wait(false)]),
          error(permission_error(lock, source_sink, _), _),
          locked_error(Dir, LockFile)),
    current_prolog_flag(pid, Pid),
    seek(Lock, 0, bof, _),
    format(Lock, '~w~n', [Pid]),
    flush_output(Lock),
    set_end_of_stream(Lock).

locked_error(Dir, LockFile) :-
    (   catch(setup_call_cleanup(open(LockFile, read, In),
                                 read_line_to_string(In, Line),
                                 close(In)),
              _, fail),
        string(Line),
        number_string(Pid, Line)
    ->  true
    ;   Pid = unknown
    ),
    throw(error(tsrrlca_db(locked(Dir, Pid)), _)).

%!  trace_db_close is det.
%
%   Close the open trace DB (if any): its registers leave memory and its lock is released.

trace_db_close :-
    (   retract(opened(_, _, Lock))
    ->  db_detach,
        close(Lock)
    ;   true
    ).

%!  trace_db_opened(?Dir) is semidet.
%
%   Dir (absolute) is the trace DB open in this process.

trace_db_opened(Dir) :-
    opened(Dir, _, _).

%!  trace_db_add(+RState, +RAction, +Trace, +Frame) is det.
%
%   Add the register of frame Frame (a non-negative integer) of trace Trace (an atom):
%   the r-state RState and r-action RAction, as rstate/1 and raction/1 give them.
%
%   @error tsrrlca_db(not_open) if no DB is open.
%   @error tsrrlca_db(duplicate_register(Trace, Frame)) if that frame is already in.
%   @error domain_error(rstate, RState) or domain_error(raction, RAction).

trace_db_add(RState, RAction, Trace, Frame) :-
    trace_db_add_all([register(RState, RAction, Trace, Frame)]).

%!  trace_db_add_all(+Registers) is det.
%
%   Add each `register(RState, RAction, Trace, Frame)` of Registers, as trace_db_add/4.
%   All are checked before any is added, so on an error none is.
%
%   @error as trace_db_add/4, and tsrrlca_db(duplicate_register(Trace, Frame)) if
%   Registers hold the same frame of a trace twice.

trace_db_add_all(Registers) :-
    must_be(list, Registers),
    (   opened(_, _, _)
    ->  true
    ;   throw(error(tsrrlca_db(not_open), _))
    ),
    maplist(checked_register, Registers, Checked),
    no_duplicate_frames(Checked),
    maplist(assert_checked, Checked).

checked_register(Register, checked(Hash, Key, RState, RAction, Trace, Frame)) :-
    (   Register = register(RState, RAction, Trace, Frame)
    ->  true
    ;   domain_error(register, Register)
    ),
    must_be(atom, Trace),
    must_be(nonneg, Frame),
    rstate_key(RState, Key),
    raction_key(RAction, _),
    rstate_key_hash(Key, Hash).

no_duplicate_frames(Checked) :-
    findall(Trace-Frame, member(checked(_, _, _, _, Trace, Frame), Checked), Frames),
    msort(Frames, Sorted),
    (   (   nextto(Trace-Frame, Trace-Frame, Sorted)
        ;   member(Trace-Frame, Sorted),
            register(_, _, _, _, Trace, Frame)
        )
    ->  throw(error(tsrrlca_db(duplicate_register(Trace, Frame)), _))
    ;   true
    ).

assert_checked(checked(Hash, Key, RState, RAction, Trace, Frame)) :-
    assert_register(Hash, Key, RState, RAction, Trace, Frame).

%!  trace_db_register(?Key, ?RState, ?RAction, ?Trace, ?Frame) is nondet.
%
%   The DB holds a register of frame Frame of trace Trace with r-state RState, whose key
%   (rstate_key/2) is Key, and r-action RAction.  With Key ground, only the registers of
%   that r-state are visited (indexed on its hash), in the order they were added.

trace_db_register(Key, RState, RAction, Trace, Frame) :-
    (   ground(Key)
    ->  rstate_key_hash(Key, Hash),
        register(Hash, Key0, RState, RAction, Trace, Frame),
        Key0 == Key
    ;   register(_, Key, RState, RAction, Trace, Frame)
    ).

%!  trace_db_registers(+Key, -Registers) is det.
%
%   Registers lists `register(RState, RAction, Trace, Frame)` for every register of the
%   r-state with key Key, in the order they were added.
%
%   @error instantiation_error if Key is not ground.

trace_db_registers(Key, Registers) :-
    must_be(ground, Key),
    findall(register(RState, RAction, Trace, Frame),
            trace_db_register(Key, RState, RAction, Trace, Frame),
            Registers).

%!  trace_db_ractions(+Key, -Counts) is det.
%
%   Counts lists `RActionKey-Count`, in the standard order of RActionKey
%   (raction_key/2), for every r-action demonstrated in the r-state with key Key, with the
%   number of registers that demonstrate it.  Empty for an r-state never demonstrated.
%
%   @error instantiation_error if Key is not ground.

trace_db_ractions(Key, Counts) :-
    must_be(ground, Key),
    findall(ActionKey,
            ( trace_db_register(Key, _, RAction, _, _),
              raction_key(RAction, ActionKey)
            ),
            ActionKeys),
    msort(ActionKeys, Sorted),
    clumped(Sorted, Counts).

%!  trace_db_rstate(?Key) is nondet.
%
%   Key is the key of an r-state with at least one register; each key once, in the order
%   of its first register.

trace_db_rstate(Key) :-
    distinct(Key, register(_, Key, _, _, _, _)).

%!  trace_db_size(-Count) is det.
%
%   Count is the number of registers in the DB.

trace_db_size(Count) :-
    predicate_property(register(_, _, _, _, _, _), number_of_clauses(Count)),
    !.
trace_db_size(0).

%!  trace_db_remove_trace(+Trace) is det.
%
%   Remove every register of trace Trace.
%
%   @error tsrrlca_db(not_open) if no DB is open.

trace_db_remove_trace(Trace) :-
    must_be(atom, Trace),
    (   opened(_, _, _)
    ->  retractall_register(_, _, _, _, Trace, _)
    ;   throw(error(tsrrlca_db(not_open), _))
    ).

                 /*******************************
                 *      JOURNAL RECOVERY        *
                 *******************************/

%!  cut_partial_line(+Journal, -Recovery) is det.
%
%   If Journal does not end in a newline, its last line was either cut short by a crash or
%   written whole with its newline lost.  A last line that reads as one complete journal
%   entry (check_journal/1's rules) is kept and given its newline; any other is removed.
%   Recovery is `none`, `newline(Line)` (line Line kept, its newline added) or `cut(Bytes)`
%   (a torn last line of Bytes bytes removed); each but `none` is reported as a warning.

cut_partial_line(Journal, Recovery) :-
    (   exists_file(Journal),
        size_file(Journal, Size),
        Size > 0,
        \+ last_byte_is_newline(Journal, Size)
    ->  last_newline_end(Journal, Size, Keep),
        (   complete_last_line(Journal, Keep, Size, Line)
        ->  append_newline(Journal),
            print_message(warning, trace_db(added_newline(Journal, Line))),
            Recovery = newline(Line)
        ;   truncate_file(Journal, Keep),
            Bytes is Size - Keep,
            print_message(warning, trace_db(cut_partial_line(Journal, Bytes))),
            Recovery = cut(Bytes)
        )
    ;   Recovery = none
    ).

%   complete_last_line(+Journal, +Start, +Size, -Line) is semidet: the bytes Start..Size of
%   Journal (its last line, line number Line) read as one journal entry and nothing more.
complete_last_line(Journal, Start, _Size, Line) :-
    catch(setup_call_cleanup(open(Journal, read, In, [encoding(utf8)]),
                             ( seek(In, Start, bof, _),
                               read_term(In, Term, [module(db), syntax_errors(error)]),
                               read_term(In, Rest, [syntax_errors(error)])
                             ),
                             close(In)),
          _, fail),
    Term \== end_of_file,
    Rest == end_of_file,
    (   Start =:= 0
    ->  Position = first
    ;   Position = later
    ),
    \+ journal_term_problem(Position, Term, _),
    line_of_offset(Journal, Start, Line).

append_newline(File) :-
    setup_call_cleanup(open(File, append, Out, [type(binary)]),
                       put_byte(Out, 0'\n),
                       close(Out)).

%   Line is the number of the line that starts at byte Offset of File.
line_of_offset(File, Offset, Line) :-
    setup_call_cleanup(open(File, read, In, [type(binary)]),
                       count_newlines(In, Offset, 0, Newlines),
                       close(In)),
    Line is Newlines + 1.

count_newlines(_, 0, N, N) :-
    !.
count_newlines(In, Left, N0, N) :-
    get_byte(In, Byte),
    (   Byte == 0'\n
    ->  N1 is N0 + 1
    ;   N1 = N0
    ),
    Left1 is Left - 1,
    count_newlines(In, Left1, N1, N).

last_byte_is_newline(File, Size) :-
    Last is Size - 1,
    byte_at(File, Last, 0'\n).

byte_at(File, Offset, Byte) :-
    setup_call_cleanup(open(File, read, In, [type(binary)]),
                       ( seek(In, Offset, bof, _),
                         get_byte(In, Byte)
                       ),
                       close(In)).

%   Keep is the size of the file up to and including its last newline (0 if none).
last_newline_end(File, Size, Keep) :-
    setup_call_cleanup(open(File, read, In, [type(binary)]),
                       scan_back(In, Size, Keep),
                       close(In)).

scan_back(_, 0, 0) :-
    !.
scan_back(In, End, Keep) :-
    Offset is End - 1,
    seek(In, Offset, bof, _),
    get_byte(In, Byte),
    (   Byte == 0'\n
    ->  Keep = End
    ;   scan_back(In, Offset, Keep)
    ).

truncate_file(File, Size) :-
    setup_call_cleanup(open(File, update, Out, [type(binary)]),
                       ( seek(Out, Size, bof, _),
                         set_end_of_stream(Out)
                       ),
                       close(Out)).

%!  check_journal(+Journal) is det.
%
%   Every term of Journal is one persistency writes for this module, with a register
%   whose hash is term_hash/2 of its key and whose key is that of its r-state.
%
%   @error tsrrlca_db(corrupt_journal(Journal, Line, Reason)) for the first bad term.

check_journal(Journal) :-
    (   exists_file(Journal)
    ->  setup_call_cleanup(open(Journal, read, In, [encoding(utf8)]),
                           check_terms(In, Journal, first),
                           close(In))
    ;   true
    ).

check_terms(In, Journal, Position) :-
    read_journal_term(In, Journal, Term, Line),
    (   Term == end_of_file
    ->  true
    ;   (   journal_term_problem(Position, Term, Reason)
        ->  throw(error(tsrrlca_db(corrupt_journal(Journal, Line, Reason)), _))
        ;   check_terms(In, Journal, later)
        )
    ).

read_journal_term(In, Journal, Term, Line) :-
    catch(read_term(In, Term, [module(db), term_position(Pos), syntax_errors(error)]),
          error(syntax_error(What), Context),
          syntax_problem(Journal, What, Context)),
    (   Term == end_of_file
    ->  line_count(In, Line)
    ;   stream_position_data(line_count, Pos, Line)
    ).

syntax_problem(Journal, What, Context) :-
    (   (   Context = file(_, Line, _, _)
        ;   Context = stream(_, Line, _, _)
        )
    ->  true
    ;   Line = unknown
    ),
    throw(error(tsrrlca_db(corrupt_journal(Journal, Line, syntax_error(What))), _)).

%   journal_term_problem(+Position, +Term, -Reason) is semidet: Term is bad, for Reason.
journal_term_problem(first, created(Time), not_a_number(Time)) :-
    !,
    \+ number(Time).
journal_term_problem(_, assert(Register), Reason) :-
    !,
    register_problem(Register, Reason).
journal_term_problem(_, retract(Register), not_a_register(Register)) :-
    !,
    \+ register_shape(Register).
journal_term_problem(_, retractall(Register, Count), not_a_retraction) :-
    !,
    \+ ( register_shape(Register),
         integer(Count)
       ).
journal_term_problem(_, Term, unexpected_term(Term)).

register_shape(register(_, _, _, _, _, _)).

register_problem(Register, not_a_register(Register)) :-
    \+ register_shape(Register),
    !.
register_problem(register(Hash, Key, RState, RAction, Trace, Frame), Reason) :-
    (   \+ ground(register(Hash, Key, RState, RAction, Trace, Frame))
    ->  Reason = not_ground
    ;   \+ ( integer(Hash), atom(Trace), integer(Frame), Frame >= 0 )
    ->  Reason = bad_types
    ;   \+ catch(rstate_key(RState, Key), _, fail)
    ->  Reason = key_not_of_rstate
    ;   \+ catch(raction_key(RAction, _), _, fail)
    ->  Reason = not_an_raction
    ;   term_hash(Key, Hash0),
        Hash0 =\= Hash
    ->  Reason = hash_mismatch
    ).

                 /*******************************
                 *           MESSAGES           *
                 *******************************/

prolog:error_message(tsrrlca_db(Error)) -->
    db_error(Error).

db_error(locked(Dir, Pid)) -->
    [ 'trace DB ~w is in use by process ~w (lock file ~w/lock); '-[Dir, Pid, Dir],
      'close it there first'
    ].
db_error(corrupt_journal(File, Line, Reason)) -->
    [ 'trace DB journal ~w, line ~w: '-[File, Line] ],
    journal_reason(Reason),
    [ '; the journal was not loaded' ].
db_error(already_open(Dir)) -->
    [ 'trace DB ~w is already open in this process; close it first'-[Dir] ].
db_error(not_open) -->
    [ 'no trace DB is open' ].
db_error(duplicate_register(Trace, Frame)) -->
    [ 'trace DB already holds frame ~w of trace ~q'-[Frame, Trace] ].

journal_reason(syntax_error(What)) -->
    !,
    [ 'syntax error (~w)'-[What] ].
journal_reason(hash_mismatch) -->
    !,
    [ 'the stored hash is not term_hash/2 of the key (written by another ',
      'SWI-Prolog version? rebuild the DB)'
    ].
journal_reason(key_not_of_rstate) -->
    !,
    [ 'the stored key is not the key of the stored r-state' ].
journal_reason(unexpected_term(Term)) -->
    !,
    [ 'not a journal entry: ~q'-[Term] ].
journal_reason(Reason) -->
    [ '~q'-[Reason] ].

prolog:message(trace_db(cut_partial_line(File, Bytes))) -->
    [ 'trace DB journal ~w ended in a half-written line (~D bytes, a write '-[File, Bytes],
      'cut short, not a complete entry); removed that line, every line before it kept'
    ].
prolog:message(trace_db(added_newline(File, Line))) -->
    [ 'trace DB journal ~w: its last line (line ~w) is a complete entry that '-[File, Line],
      'lacked its newline; kept it and added the newline'
    ].
