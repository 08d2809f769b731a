:- module(trace_db,
          [ trace_db_open/1,            % +Dir
            trace_db_open/2,            % +Dir, -Recovery
            trace_db_open/3,            % +Dir, +Kinds, -Recovery
            trace_db_close/0,
            trace_db_opened/1,          % ?Dir
            trace_db_add/4,             % +RState, +RAction, +Trace, +Frame
            trace_db_add_all/1,         % +Registers
            trace_db_register/5,        % ?Key, ?RState, ?RAction, ?Trace, ?Frame
            trace_db_registers/2,       % +Key, -Registers
            trace_db_ractions/2,        % +Key, -Counts
            trace_db_rstate/1,          % ?Key
            trace_db_size/1,            % -Count
            trace_db_trace_sizes/1,     % -Sizes
            trace_db_next_frame/2,      % +Trace, -Next
            trace_db_remove_trace/1,    % +Trace
            trace_db_remove_frames/4,   % +Match, +Name, +First, -Count
            trace_db_key_elements/1,    % -Kinds
            trace_db_stored_key/2,      % +Dir, -Kinds
            trace_db_shapes/2,          % +Context, -Shapes
            trace_db_snapshot/0
          ]).
% Arithmetic compiled to virtual-machine instructions in this file (the flag is scoped to
% the file): the same functions on the same numbers, without a call to is/2 and the
% comparisons each (they are most of a frame's r-state).
:- set_prolog_flag(optimise, true).
:- use_module(library(error), [must_be/2, domain_error/2]).
:- use_module(library(lists), [member/2, nextto/3, append/3, max_list/2]).
:- use_module(library(apply), [maplist/2, maplist/3, foldl/4, include/3, exclude/3]).
:- use_module(library(pairs), [pairs_keys/2, pairs_values/2]).
:- use_module(library(ordsets), [ord_subtract/3, ord_memberchk/2, ord_union/3]).
:- use_module(library(filesex), [make_directory_path/1, directory_file_path/3]).
:- use_module(library(readutil), [read_line_to_string/2]).
:- use_module(library(http/json), [json_read/3]).
:- use_module(rstate,
              [ rstate_key/3,
                rstate_key_hash/2,
                raction_key/2,
                rstate_term/8,
                key_elements/1,
                checked_key_elements/2
              ]).

/** <module> The trace DB: r-state/r-action registers of the demonstrations

Behavioural cloning (Algorithm 1 of the paper) turns every frame of every trace into a
*register*: the r-state, the r-action (both with their numeric values, as rstate/1 and
raction/1 give them), the trace it came from and the frame number.  Stage 1 asks the DB
which r-actions were demonstrated in an r-state; stage 2 asks for all registers of an
r-state.

The DB lives in a directory:

  - `trace_db.journal`: the journal, one term per line: `created(Time)`, then
    `key_elements(Kinds)` (the r-state key the registers were made with, rstate_key/3 on
    Kinds), then `assert(register(Hash, Key, RState, RAction, Trace,
    Frame))` per register and `retractall(register(...), Count)` per removal.  Every write
    is flushed before the call returns (a process killed with SIGKILL loses no complete
    register).  It is the DB: everything else is derived from it.
  - `trace_db.snapshot`: the index of the journal up to some line, written (atomically)
    once the DB holds `trace_db_snapshot_registers` registers or more (a Prolog flag,
    default 10,000), so that opening reads the index and only the journal lines after it.
    It is recognised as the index of this journal by the journal's `created` time, key,
    length and last bytes it covers; anything else and it is ignored (and rewritten).
  - `lock`: held (an exclusive lock on the open file, released when the process ends)
    while a process has the DB open, and holding that process's id.  A second process
    gets an error naming it.

In memory the DB is an index, not the registers: for each r-state key (rstate_key/3 on
the DB's Kinds, found
through term_hash/2 of the key, first-argument indexed, and compared with ==/2 so that hash
collisions cannot mix r-states) the journal offsets of its registers and the count of each
r-action demonstrated; for each trace its frames; and, from the first trace_db_shapes/2
call on, for each *shape* (the nominal descriptions of every element of an r-state, what
similar.pl matches) its offsets.  A register's r-state
and r-action are read from the journal when asked for, and kept for the r-states asked
about, until one of their registers changes.

Opening checks every journal line it reads (syntax, a known entry, a register whose key is
that of its r-state and whose hash that of its key), so a bad journal never half-loads.  A
last line without its newline is kept (the newline added) when it is a complete entry, and
cut off when it is not (a write cut short by a crash), with a warning saying which; any
other damage raises `tsrrlca_db(corrupt_journal(File, Line, Reason))`.  The key is a
value: trace_db_open/3 is given the key its caller looks registers up with (an
interactive session's trace_db_open/1,2 the setting `rstate:key_elements`), and a journal
that records another raises `tsrrlca_db(key_mismatch(Dir, Stored, Given))`: its registers
could never be found.

```
?- trace_db_open('/tmp/db'),
   trace_db_add(RState, RAction, nav01, 17),
   rstate_key(RState, Key),
   trace_db_ractions(Key, Counts).
Counts = [(go(nil), turn(right))-1].
```
*/

:- create_prolog_flag(trace_db_snapshot_registers, 10000, [type(integer), keep(true)]).

:- dynamic
    opened/3,                           % Dir, Journal, LockStream
    journal_out/2,                      % AppendStream, BytesBefore
    journal_in/1,                       % ReadStream
    journal_key/1,                      % Kinds or none: the key the journal records
    db_key/1,                           % Kinds: the key of the open DB's registers
    journal_created/1,                  % Time
    snapshot_covers/2,                  % Bytes, Lines of the journal in trace_db.snapshot
    rkey/3,                             % Hash, KeyId, Key
    key_counts/2,                       % KeyId, [RActionKey-Count, ...]
    key_base/2,                         % KeyId, Offsets (ascending)
    key_added/2,                        % KeyId, Offset
    key_cache/2,                        % KeyId, [Offset-register(S, A, T, F), ...]
    rshape/5,                           % Hash, ShapeId, Shape, KeyId, Context
    context_shape/2,                    % ContextHash, ShapeId
    shape_base/2,                       % ShapeId, Offsets (ascending)
    shape_added/2,                      % ShapeId, Offset
    trace_base/2,                       % Trace, [Frame-Offset, ...] (ascending offsets)
    trace_added/3,                      % Trace, Frame, Offset
    shapes_indexed/0.                   % the shape index is built (on first use)

:- multifile
    prolog:error_message//1,
    prolog:message//1.

journal_name('trace_db.journal').
snapshot_name('trace_db.snapshot').

%!  trace_db_open(+Dir) is det.
%!  trace_db_open(+Dir, -Recovery) is det.
%
%   trace_db_open/3 with the key of rstate_key/2 (the setting `rstate:key_elements`): the
%   DB of an interactive session.

trace_db_open(Dir) :-
    trace_db_open(Dir, _Recovery).

trace_db_open(Dir, Recovery) :-
    key_elements(Kinds),
    trace_db_open(Dir, Kinds, Recovery).

%!  trace_db_open(+Dir, +Kinds, -Recovery) is det.
%
%   Open (creating it if needed) the trace DB in directory Dir, whose registers are keyed
%   on Kinds (rstate_key/3; atoms or strings).  A new journal records Kinds; a journal that
%   records another key is refused, since none of its registers could be found by a key
%   on Kinds (a journal of an older version, which records none, is checked against its
%   `key_elements.json`, and keyed on Kinds when it has none either).  Recovery is `none`,
%   `cut(Bytes)` if a half-written last line of Bytes bytes was removed from the journal,
%   or `newline(Line)` if its complete last line Line lacked its newline and was given
%   one.  Opening the DB that is already open, with the same key, does nothing.
%
%   @error domain_error(key_element_spec, Spec) for an entry of Kinds that is not one.
%   @error tsrrlca_db(locked(Dir, Pid)) if another process has the DB open.
%   @error tsrrlca_db(corrupt_journal(File, Line, Reason)) if the journal is damaged.
%   @error tsrrlca_db(key_mismatch(Dir, Stored, Kinds)) if its key is not Kinds.
%   @error tsrrlca_db(already_open(OtherDir)) if another DB is open in this process.

trace_db_open(Dir0, Kinds0, Recovery) :-
    must_be(text, Dir0),
    checked_key_elements(Kinds0, Kinds),
    make_directory_path(Dir0),
    absolute_file_name(Dir0, Dir, [file_type(directory)]),
    (   opened(Open, _, _)
    ->  (   Open == Dir
        ->  db_key(Current),
            (   Current == Kinds
            ->  Recovery = none
            ;   throw(error(tsrrlca_db(key_mismatch(Dir, Current, Kinds)), _))
            )
        ;   throw(error(tsrrlca_db(already_open(Open)), _))
        )
    ;   open_db(Dir, Kinds, Recovery)
    ).

open_db(Dir, Kinds, Recovery) :-
    journal_name(Name),
    directory_file_path(Dir, Name, Journal),
    lock_db(Dir, Lock),
    catch(load_journal(Dir, Journal, Kinds, Recovery),
          Error,
          ( clear_index,
            close(Lock),
            throw(Error)
          )),
    assertz(opened(Dir, Journal, Lock)),
    catch(maybe_snapshot, Error, print_message(warning, Error)).

%   The key is checked before anything else, so that a DB refused for its key is left
%   as it was (its last line is not cut by the rules of another key).
load_journal(Dir, Journal, Given, Recovery) :-
    (   trace_db_stored_key(Dir, Stored)
    ->  (   Stored == Given
        ->  true
        ;   throw(error(tsrrlca_db(key_mismatch(Dir, Stored, Given)), _))
        )
    ;   true
    ),
    assertz(db_key(Given)),
    cut_partial_line(Journal, Given, Recovery),
    (   exists_file(Journal),
        size_file(Journal, Size),
        Size > 0
    ->  true
    ;   new_journal(Journal, Given)
    ),
    journal_header(Journal, Created, Kinds),
    open(Journal, read, In, [encoding(utf8)]),      % registers are read through it
    assertz(journal_in(In)),
    assertz(journal_created(Created)),
    assertz(journal_key(Kinds)),
    setup_call_cleanup(open(Journal, read, Load, [encoding(utf8)]),
                       (   load_snapshot(Dir, Journal, Created, Kinds, Bytes, Lines)
                       ->  assertz(snapshot_covers(Bytes, Lines)),
                           seek(Load, Bytes, bof, _),
                           load_terms(Load, Journal, Given, Lines, later)
                       ;   load_terms(Load, Journal, Given, 0, first)
                       ),
                       close(Load)),
    size_file(Journal, End),
    open(Journal, append, Out, [encoding(utf8), close_on_abort(false)]),
    assertz(journal_out(Out, End)).

%   A new (or empty) journal: its creation time and the key of its registers.
new_journal(Journal, Kinds) :-
    get_time(Now),
    setup_call_cleanup(open(Journal, write, Out, [encoding(utf8)]),
                       ( write_entry(Out, created(Now)),
                         write_entry(Out, key_elements(Kinds))
                       ),
                       close(Out)).

write_entry(Out, Entry) :-
    format(Out, '~W.~n', [Entry, [quoted(true), numbervars(true), module(db)]]).

%   journal_header(+Journal, -Created, -Kinds): the journal's created/1 time (0 if it
%   has none) and key_elements/1 (`none` for a journal written before the key was
%   recorded).
journal_header(Journal, Created, Kinds) :-
    setup_call_cleanup(open(Journal, read, In, [encoding(utf8)]),
                       read_header(In, Journal, Created, Kinds),
                       close(In)).

read_header(In, Journal, Created, Kinds) :-
    read_journal_term(In, Journal, First, _),
    (   First = created(Time),
        number(Time)
    ->  Created = Time,
        read_journal_term(In, Journal, Second, _),
        (   Second = key_elements(Kinds0),
            is_list(Kinds0)
        ->  Kinds = Kinds0
        ;   Kinds = none
        )
    ;   Created = 0,
        Kinds = none
    ).

%   key_elements.json, a JSON list of strings, read as a Prolog list of atoms.  Fails
%   (silently) when the file is missing or is not such a list.
json_key(Dir, Kinds) :-
    directory_file_path(Dir, 'key_elements.json', File),
    exists_file(File),
    catch(setup_call_cleanup(open(File, read, In, [encoding(utf8)]),
                             json_read(In, Kinds, [value_string_as(atom)]),
                             close(In)),
          _, fail),
    is_list(Kinds),
    maplist(atom, Kinds).

%!  trace_db_stored_key(+Dir, -Kinds) is semidet.
%
%   Kinds is the r-state key the trace DB in directory Dir was built with: its journal's
%   key_elements/1 line, else (a DB of an older version) its key_elements.json.  Fails if
%   neither records it.  The DB need not be open.

trace_db_stored_key(Dir, Kinds) :-
    must_be(text, Dir),
    journal_name(Name),
    directory_file_path(Dir, Name, Journal),
    (   exists_file(Journal),
        catch(journal_header(Journal, _, Kinds0), error(tsrrlca_db(_), _), fail),
        Kinds0 \== none
    ->  Kinds = Kinds0
    ;   json_key(Dir, Kinds)
    ).

%!  trace_db_key_elements(-Kinds) is det.
%
%   Kinds is the r-state key the open DB's journal records (`none` for a DB of an older
%   version that did not record it; its registers are keyed on the key it was opened
%   with, trace_db_open/3).
%
%   @error tsrrlca_db(not_open) if no DB is open.

trace_db_key_elements(Kinds) :-
    check_open,
    journal_key(Kinds).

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
%   Close the open trace DB (if any): its index leaves memory (after the snapshot is
%   brought up to date, when the DB is large enough to have one) and its lock is released.

trace_db_close :-
    (   opened(_, _, _)
    ->  catch(maybe_snapshot, Error, print_message(warning, Error)),
        retract(opened(_, _, Lock)),
        clear_index,
        close(Lock)
    ;   true
    ).

clear_index :-
    forall(retract(journal_out(Out, _)), close(Out)),
    forall(retract(journal_in(In)), close(In)),
    retractall(journal_key(_)),
    retractall(db_key(_)),
    retractall(journal_created(_)),
    retractall(snapshot_covers(_, _)),
    retractall(rkey(_, _, _)),
    retractall(key_counts(_, _)),
    retractall(key_base(_, _)),
    retractall(key_added(_, _)),
    retractall(key_cache(_, _)),
    retractall(rshape(_, _, _, _, _)),
    retractall(context_shape(_, _)),
    retractall(shape_base(_, _)),
    retractall(shape_added(_, _)),
    retractall(trace_base(_, _)),
    retractall(trace_added(_, _, _)),
    retractall(shapes_indexed),
    flag(trace_db_size, _, 0),
    flag(trace_db_lines, _, 0),
    shapes_changed(reset).

%!  trace_db_opened(?Dir) is semidet.
%
%   Dir (absolute) is the trace DB open in this process.

trace_db_opened(Dir) :-
    opened(Dir, _, _).

check_open :-
    (   opened(_, _, _)
    ->  true
    ;   throw(error(tsrrlca_db(not_open), _))
    ).

                 /*******************************
                 *            ADDING            *
                 *******************************/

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
%   All are checked before any is added, so on an error none is.  The journal is flushed
%   once, after the last.
%
%   @error as trace_db_add/4, and tsrrlca_db(duplicate_register(Trace, Frame)) if
%   Registers hold the same frame of a trace twice.

trace_db_add_all(Registers) :-
    must_be(list, Registers),
    check_open,
    maplist(checked_register, Registers, Checked),
    no_duplicate_frames(Checked),
    journal_out(Out, Before),
    maplist(append_register(Out, Before), Checked),
    flush_output(Out).

checked_register(Register, checked(Hash, Key, RState, RAction, Trace, Frame)) :-
    (   Register = register(RState, RAction, Trace, Frame)
    ->  true
    ;   domain_error(register, Register)
    ),
    must_be(atom, Trace),
    must_be(nonneg, Frame),
    db_key(Kinds),
    rstate_key(Kinds, RState, Key),
    raction_key(RAction, _),
    rstate_key_hash(Key, Hash).

no_duplicate_frames(Checked) :-
    findall(Trace-Frame, member(checked(_, _, _, _, Trace, Frame), Checked), Frames),
    msort(Frames, Sorted),
    (   (   nextto(Trace-Frame, Trace-Frame, Sorted)
        ;   member(Trace-Frame, Sorted),
            trace_frame(Trace, Frame, _)
        )
    ->  throw(error(tsrrlca_db(duplicate_register(Trace, Frame)), _))
    ;   true
    ).

append_register(Out, Before, checked(Hash, Key, RState, RAction, Trace, Frame)) :-
    byte_count(Out, Written),
    Offset is Before + Written,
    write_entry(Out, assert(register(Hash, Key, RState, RAction, Trace, Frame))),
    index_register(Offset, Hash, Key, RState, RAction, Trace, Frame),
    flag(trace_db_lines, L, L + 1).

                 /*******************************
                 *           THE INDEX          *
                 *******************************/

%   index_register(+Offset, +Hash, +Key, +RState, +RAction, +Trace, +Frame): the register
%   written at byte Offset of the journal joins the index.
index_register(Offset, Hash, Key, RState, RAction, Trace, Frame) :-
    key_id(Hash, Key, KeyId),
    raction_key(RAction, ActionKey),
    change_count(KeyId, ActionKey, 1),
    assertz(key_added(KeyId, Offset)),
    retractall(key_cache(KeyId, _)),
    (   shapes_indexed
    ->  index_shape(Offset, KeyId, RState)
    ;   true
    ),
    assertz(trace_added(Trace, Frame, Offset)),
    flag(trace_db_size, N, N + 1).

index_shape(Offset, KeyId, RState) :-
    rstate_shape(RState, Shape, Context),
    term_hash(Context-Shape, ShapeHash),
    shape_id(ShapeHash, Shape, KeyId, Context, ShapeId, New),
    assertz(shape_added(ShapeId, Offset)),
    (   New == true
    ->  rkey(_, KeyId, Key),
        !,
        shapes_changed(created(ShapeId, Context, Shape, Key, Offset))
    ;   true
    ).

%!  shape_event(+Event) is semidet.
%
%   Hook, called for every change of the shape index (multifile; similar.pl keeps an index
%   of descriptions by it): `created(ShapeId, Context, Shape, Key, First)` when a register
%   at offset First brings a shape no register had (the shape that trace_db_shapes/2 then
%   lists), and `reset` when shapes may have gone or changed their first register (a
%   removal, or the DB opened or closed).  Its failure or error is ignored.

:- multifile shape_event/1.
:- dynamic shape_event/1.

shapes_changed(Event) :-
    forall(clause(shape_event(Event), Body), ignore(catch(Body, _, true))).

%   The shape index is built on its first use (trace_db_shapes/2), reading every register,
%   and kept up to date from then on: opening a large DB does not pay for it.
ensure_shapes :-
    (   shapes_indexed
    ->  true
    ;   findall(Offset-KeyId,
                ( rkey(_, KeyId, _),
                  key_offsets(KeyId, Offsets),
                  member(Offset, Offsets)
                ),
                Pairs),
        msort(Pairs, Sorted),
        forall(member(Offset-KeyId, Sorted),
               ( read_register(Offset, _, RState, _, _, _),
                 index_shape(Offset, KeyId, RState)
               )),
        assertz(shapes_indexed)
    ).

key_id(Hash, Key, KeyId) :-
    (   rkey(Hash, KeyId0, Key0),
        Key0 == Key
    ->  KeyId = KeyId0
    ;   flag(trace_db_ids, KeyId, KeyId + 1),
        assertz(rkey(Hash, KeyId, Key)),
        assertz(key_counts(KeyId, []))
    ).

shape_id(Hash, Shape, KeyId, Context, ShapeId, New) :-
    (   rshape(Hash, ShapeId0, Shape0, _, Context0),
        Shape0 == Shape,
        Context0 == Context
    ->  ShapeId = ShapeId0,
        New = false
    ;   New = true,
        flag(trace_db_ids, ShapeId, ShapeId + 1),
        assertz(rshape(Hash, ShapeId, Shape, KeyId, Context)),
        term_hash(Context, ContextHash),
        assertz(context_shape(ContextHash, ShapeId))
    ).

change_count(KeyId, ActionKey, Delta) :-
    retract(key_counts(KeyId, Counts0)),
    (   nextto_count(Counts0, ActionKey, Delta, Counts)
    ->  true
    ;   Counts = Counts0
    ),
    assertz(key_counts(KeyId, Counts)).

%   The standard-order list of ActionKey-Count, with Delta added to ActionKey's count
%   (entries that reach 0 are dropped).
nextto_count([], ActionKey, Delta, Counts) :-
    (   Delta > 0
    ->  Counts = [ActionKey-Delta]
    ;   Counts = []
    ).
nextto_count([K-C|Rest], ActionKey, Delta, Counts) :-
    compare(Order, ActionKey, K),
    (   Order == (=)
    ->  C1 is C + Delta,
        (   C1 > 0
        ->  Counts = [K-C1|Rest]
        ;   Counts = Rest
        )
    ;   Order == (<)
    ->  (   Delta > 0
        ->  Counts = [ActionKey-Delta, K-C|Rest]
        ;   Counts = [K-C|Rest]
        )
    ;   Counts = [K-C|Counts1],
        nextto_count(Rest, ActionKey, Delta, Counts1)
    ).

%   rstate_shape(+RState, -Shape, -Context): Shape is the nominal description of every
%   element of RState (each list sorted), Context its place, goal position and
%   goal_reached, `context(Place, Goal, Reached)`.
rstate_shape(RState, shape(DoorShape, WallShape, CornerShape, ObstacleShape),
             context(Place, Goal, Reached)) :-
    rstate_term(RState, Place, Doors, Walls, Corners, Obstacles, Goal, Reached),
    nominal(Doors, 2, DoorShape),
    nominal(Walls, 3, WallShape),
    nominal(Corners, 2, CornerShape),
    nominal(Obstacles, 2, ObstacleShape).

nominal(Elements, Arity, Sorted) :-
    maplist(nominal_prefix(Arity), Elements, Nominals),
    msort(Nominals, Sorted).

nominal_prefix(2, [Orientation, Distance|_], [Orientation, Distance]).
nominal_prefix(3, [Orientation, Distance, Length|_], [Orientation, Distance, Length]).

%   The offsets of the registers of a key or shape, ascending (the order they were added).
key_offsets(KeyId, Offsets) :-
    base_then_added(key_base(KeyId), Offset, key_added(KeyId, Offset), Offsets).

shape_offsets(ShapeId, Offsets) :-
    base_then_added(shape_base(ShapeId), Offset, shape_added(ShapeId, Offset), Offsets).

%   The Frame-Offset pairs of a trace, ascending by offset.
trace_pairs(Trace, Pairs) :-
    base_then_added(trace_base(Trace), Frame-Offset, trace_added(Trace, Frame, Offset), Pairs).

%   base_then_added(:Base, ?Template, :Added, -Items): Items is the list of the snapshot,
%   call(Base, List) (none: []), followed by every Template of Added since (journal order).
base_then_added(Base, Template, Added, Items) :-
    (   call(Base, BaseItems)
    ->  true
    ;   BaseItems = []
    ),
    findall(Template, Added, AddedItems),
    append(BaseItems, AddedItems, Items).

trace_frame(Trace, Frame, Offset) :-
    (   trace_base(Trace, Base),
        memberchk(Frame-Offset, Base)
    ->  true
    ;   trace_added(Trace, Frame, Offset)
    ->  true
    ).

%   The registers of KeyId as Offset-register(RState, RAction, Trace, Frame), in the order
%   they were added: read from the journal once, then kept until the key's registers change.
key_registers(KeyId, Pairs) :-
    (   key_cache(KeyId, Pairs0)
    ->  Pairs = Pairs0
    ;   key_offsets(KeyId, Offsets),
        rkey(_, KeyId, Key),
        maplist(register_at(Key), Offsets, Pairs0),
        assertz(key_cache(KeyId, Pairs0)),
        Pairs = Pairs0
    ).

register_at(Key, Offset, Offset-register(RState, RAction, Trace, Frame)) :-
    read_register(Offset, Key0, RState, RAction, Trace, Frame),
    (   Key0 == Key
    ->  true
    ;   journal_changed(Offset)
    ).

%   read_register(+Offset, -Key, -RState, -RAction, -Trace, -Frame): the register at byte
%   Offset of the journal (its arguments are unified once it is read).
read_register(Offset, Key, RState, RAction, Trace, Frame) :-
    read_register(Offset, Register),
    Register = register(_, Key, RState, RAction, Trace, Frame).

read_register(Offset, Register) :-
    journal_in(In),
    seek(In, Offset, bof, _),
    catch(read_term(In, Term, [module(db), syntax_errors(error)]), _, fail),
    Term = assert(Register),
    Register = register(_, _, _, _, _, _),
    !.
read_register(Offset, _) :-
    journal_changed(Offset).

journal_changed(Offset) :-
    opened(_, Journal, _),
    throw(error(tsrrlca_db(corrupt_journal(Journal, offset(Offset), changed_while_open)), _)).

                 /*******************************
                 *           LOOK-UPS           *
                 *******************************/

%!  trace_db_register(?Key, ?RState, ?RAction, ?Trace, ?Frame) is nondet.
%
%   The DB holds a register of frame Frame of trace Trace with r-state RState, whose key
%   (rstate_key/3 on the DB's key) is Key, and r-action RAction, in the order they were added.  With Key
%   ground only the registers of that r-state are read (indexed on its hash); otherwise
%   those of every key that unifies with Key.

trace_db_register(Key, RState, RAction, Trace, Frame) :-
    (   ground(Key)
    ->  known_key(Key, KeyId),
        !,
        key_registers(KeyId, Pairs),
        member(_-register(RState, RAction, Trace, Frame), Pairs)
    ;   findall(Offset-KeyId,
                ( rkey(_, KeyId, Key0),
                  \+ Key0 \= Key,
                  key_offsets(KeyId, Offsets),
                  member(Offset, Offsets)
                ),
                Found),
        msort(Found, Sorted),
        member(Offset-KeyId, Sorted),
        rkey(_, KeyId, Key),
        read_register(Offset, Key, RState, RAction, Trace, Frame)
    ).

%!  trace_db_registers(+Key, -Registers) is det.
%
%   Registers lists `register(RState, RAction, Trace, Frame)` for every register of the
%   r-state with key Key, in the order they were added.
%
%   @error instantiation_error if Key is not ground.

trace_db_registers(Key, Registers) :-
    must_be(ground, Key),
    (   known_key(Key, KeyId)
    ->  key_registers(KeyId, Pairs),
        pairs_values(Pairs, Registers)
    ;   Registers = []
    ).

%!  trace_db_ractions(+Key, -Counts) is det.
%
%   Counts lists `RActionKey-Count`, in the standard order of RActionKey
%   (raction_key/2), for every r-action demonstrated in the r-state with key Key, with the
%   number of registers that demonstrate it.  Empty for an r-state never demonstrated.
%   Kept up to date on every change: the look-up reads no register.
%
%   @error instantiation_error if Key is not ground.

trace_db_ractions(Key, Counts) :-
    must_be(ground, Key),
    (   known_key(Key, KeyId)
    ->  key_counts(KeyId, Counts)
    ;   Counts = []
    ).

%   known_key(+Key, -KeyId) is semidet: KeyId is the id of the ground r-state key Key,
%   found through its hash, when the DB holds an r-state with that key.
known_key(Key, KeyId) :-
    rstate_key_hash(Key, Hash),
    rkey(Hash, KeyId, Key0),
    Key0 == Key,
    !.

%!  trace_db_rstate(?Key) is nondet.
%
%   Key is the key of an r-state with at least one register; each key once, in the order
%   of its first register.

trace_db_rstate(Key) :-
    findall(First-KeyId,
            ( rkey(_, KeyId, _),
              key_offsets(KeyId, [First|_])
            ),
            Pairs),
    msort(Pairs, Sorted),
    member(_-KeyId, Sorted),
    rkey(_, KeyId, Key).

%!  trace_db_shapes(+Context, -Shapes) is det.
%
%   Shapes lists `shape(First, ShapeId, Shape, Key)` for every distinct nominal
%   description Shape (`shape(Doors, Walls, Corners, Obstacles)`, the nominal values of
%   every element, each list sorted) of the registers whose r-state has place, goal
%   position and goal_reached `context(Place, Goal, Reached)`, ordered by First, the
%   offset of its first register; Key is the r-state key of its registers and ShapeId a
%   number that no other shape has in this process.

trace_db_shapes(Context, Shapes) :-
    must_be(ground, Context),
    (   opened(_, _, _)
    ->  ensure_shapes
    ;   true
    ),
    term_hash(Context, ContextHash),
    findall(shape(First, ShapeId, Shape, Key),
            ( context_shape(ContextHash, ShapeId),
              rshape(_, ShapeId, Shape, KeyId, Context0),
              Context0 == Context,
              shape_offsets(ShapeId, [First|_]),
              rkey(_, KeyId, Key)
            ),
            Unsorted),
    msort(Unsorted, Shapes).

%!  trace_db_size(-Count) is det.
%
%   Count is the number of registers in the DB (0 when none is open).

trace_db_size(Count) :-
    flag(trace_db_size, Count, Count).

%!  trace_db_trace_sizes(-Sizes) is det.
%
%   Sizes lists `Trace-Count` for every trace with registers in the DB, in the order of
%   each trace's first register.

trace_db_trace_sizes(Sizes) :-
    findall(First-(Trace-Count),
            ( distinct_trace(Trace),
              trace_pairs(Trace, Pairs),
              Pairs = [_-First|_],
              length(Pairs, Count)
            ),
            Keyed),
    msort(Keyed, Sorted),
    pairs_values(Sorted, Sizes).

%!  trace_db_next_frame(+Trace, -Next) is det.
%
%   Next is one past the highest frame number of trace Trace (an atom or string) in the
%   DB (0 if it has none).

trace_db_next_frame(Trace0, Next) :-
    must_be(text, Trace0),
    atom_string(Trace, Trace0),
    trace_pairs(Trace, Pairs),
    pairs_keys(Pairs, Frames),
    (   max_list(Frames, Max)
    ->  Next is Max + 1
    ;   Next = 0
    ).

                 /*******************************
                 *           REMOVING           *
                 *******************************/

%!  trace_db_remove_trace(+Trace) is det.
%
%   Remove every register of trace Trace.
%
%   @error tsrrlca_db(not_open) if no DB is open.

trace_db_remove_trace(Trace) :-
    must_be(atom, Trace),
    check_open,
    trace_pairs(Trace, Pairs),
    length(Pairs, Count),
    (   Count > 0
    ->  journal_out(Out, _),
        write_entry(Out, retractall(register(_, _, _, _, Trace, _), Count)),
        flush_output(Out),
        flag(trace_db_lines, L, L + 1),
        pairs_values(Pairs, Offsets),
        unindex(Offsets)
    ;   true
    ).

%!  trace_db_remove_frames(+Match, +Name, +First, -Count) is det.
%
%   Remove the registers from frame First on of the traces named Name (Match `name`) or
%   whose name starts with Name (Match `prefix`); Count is how many were removed.
%
%   @error tsrrlca_db(not_open) if no DB is open.

trace_db_remove_frames(Match, Name0, First, Count) :-
    must_be(oneof([name, prefix]), Match),
    must_be(nonneg, First),
    check_open,
    atom_string(Name, Name0),
    findall(Trace-Frame-Offset,
            ( matching_trace(Match, Name, Trace),
              trace_pairs(Trace, Pairs),
              member(Frame-Offset, Pairs),
              Frame >= First
            ),
            Found),
    length(Found, Count),
    (   Count > 0
    ->  journal_out(Out, _),
        forall(member(Trace-Frame-_, Found),
               write_entry(Out, retractall(register(_, _, _, _, Trace, Frame), 1))),
        flush_output(Out),
        flag(trace_db_lines, L, L + Count),
        findall(Offset, member(_-_-Offset, Found), Offsets),
        unindex(Offsets)
    ;   true
    ).

matching_trace(name, Name, Name).
matching_trace(prefix, Prefix, Trace) :-
    findall(T, ( trace_base(T, _) ; trace_added(T, _, _) ), Traces0),
    sort(Traces0, Traces),
    member(Trace, Traces),
    sub_atom(Trace, 0, _, _, Prefix).

%   unindex(+Offsets): the registers at Offsets leave the index.
unindex(Offsets0) :-
    sort(Offsets0, Offsets),
    maplist(unindex_register, Offsets, KeyIds0),
    sort(KeyIds0, KeyIds),
    forall(( member(KeyId, KeyIds),
             key_counts(KeyId, [])
           ),
           ( retractall(rkey(_, KeyId, _)),
             retractall(key_counts(KeyId, _)),
             retractall(key_base(KeyId, _)),
             retractall(key_cache(KeyId, _))
           )).

unindex_register(Offset, KeyId) :-
    read_register(Offset, Key, RState, RAction, Trace, Frame),
    term_hash(Key, Hash),
    rkey(Hash, KeyId, Key0),
    Key0 == Key,
    !,
    raction_key(RAction, ActionKey),
    change_count(KeyId, ActionKey, -1),
    remove_offset(key_base, key_added, KeyId, Offset),
    retractall(key_cache(KeyId, _)),
    (   shapes_indexed
    ->  unindex_shape(Offset, RState)
    ;   true
    ),
    (   retract(trace_added(Trace, Frame, Offset))
    ->  true
    ;   retract(trace_base(Trace, Pairs0)),
        exclude(==(Frame-Offset), Pairs0, Pairs),
        (   Pairs == []
        ->  true
        ;   assertz(trace_base(Trace, Pairs))
        )
    ),
    flag(trace_db_size, N, N - 1).

unindex_shape(Offset, RState) :-
    rstate_shape(RState, Shape, Context),
    term_hash(Context-Shape, ShapeHash),
    rshape(ShapeHash, ShapeId, Shape0, _, Context0),
    Shape0 == Shape,
    Context0 == Context,
    !,
    remove_offset(shape_base, shape_added, ShapeId, Offset),
    shapes_changed(reset),
    (   shape_offsets(ShapeId, [])
    ->  retractall(rshape(_, ShapeId, _, _, _)),
        retractall(context_shape(_, ShapeId)),
        retractall(shape_base(ShapeId, _))
    ;   true
    ).

remove_offset(Base, Added, Id, Offset) :-
    Retract =.. [Added, Id, Offset],
    (   retract(Retract)
    ->  true
    ;   BaseGoal =.. [Base, Id, Offsets0],
        retract(BaseGoal),
        ord_subtract(Offsets0, [Offset], Offsets),
        NewBase =.. [Base, Id, Offsets],
        assertz(NewBase)
    ).

                 /*******************************
                 *       LOADING THE JOURNAL    *
                 *******************************/

%   load_terms(+In, +Journal, +Kinds, +LinesBefore, +Position): check (registers keyed on
%   Kinds) and index every entry of the journal from In's position (the start of a line)
%   on, LinesBefore lines preceding it; Position is `first` at the start of the journal.  A stream's line count goes on
%   across seek/4, so lines are counted from the count at the start.
load_terms(In, Journal, Kinds, LinesBefore, Position) :-
    line_count(In, Start),
    Origin is LinesBefore + 1 - Start,
    load_terms_(In, Journal, Kinds, Origin, Position).

load_terms_(In, Journal, Kinds, Origin, Position) :-
    byte_count(In, Offset),
    read_journal_term(In, Journal, Origin, Term, Line),
    (   Term == end_of_file
    ->  true
    ;   (   journal_term_problem(Position, Kinds, Term, Reason)
        ->  throw(error(tsrrlca_db(corrupt_journal(Journal, Line, Reason)), _))
        ;   true
        ),
        load_entry(Term, Offset),
        flag(trace_db_lines, _, Line),
        next_position(Position, Term, Next),
        load_terms_(In, Journal, Kinds, Origin, Next)
    ).

next_position(first, created(_), second) :-
    !.
next_position(_, _, later).

load_entry(created(_), _).
load_entry(key_elements(_), _).
load_entry(assert(register(Hash, Key, RState, RAction, Trace, Frame)), Offset) :-
    index_register(Offset, Hash, Key, RState, RAction, Trace, Frame).
load_entry(retract(Register), _) :-
    (   matching_offsets(Register, [Offset|_])
    ->  unindex([Offset])
    ;   true
    ).
load_entry(retractall(Register, _Count), _) :-
    matching_offsets(Register, Offsets),
    unindex(Offsets).

%   The offsets of the registers that unify with Register, ascending.  Registers are read
%   from the journal only when Register constrains more than their trace and frame.
matching_offsets(register(Hash, Key, RState, RAction, Trace, Frame), Offsets) :-
    (   atom(Trace)
    ->  Traces = [Trace]
    ;   findall(T, ( trace_base(T, _) ; trace_added(T, _, _) ), Traces0),
        sort(Traces0, Traces)
    ),
    Rest = r(Hash, Key, RState, RAction),
    findall(Offset,
            ( member(T, Traces),
              trace_pairs(T, Pairs),
              member(F-Offset, Pairs),
              \+ F \= Frame,
              (   \+ \+ Rest = r(_, _, _, _), term_variables(Rest, Vs), Vs = [_, _, _, _]
              ->  true
              ;   read_register(Offset, K, S, A, T, F),
                  \+ r(_, K, S, A) \= r(Hash, Key, RState, RAction)
              )
            ),
            Offsets0),
    sort(Offsets0, Offsets).

                 /*******************************
                 *           SNAPSHOT           *
                 *******************************/

%!  trace_db_snapshot is det.
%
%   Write the open DB's index to `trace_db.snapshot` now (atomically), covering the whole
%   journal.
%
%   @error tsrrlca_db(not_open) if no DB is open.

trace_db_snapshot :-
    check_open,
    write_snapshot.

%   Bring the snapshot up to date when the DB is large enough to have one and enough
%   journal lines lie beyond it (at least the flag's number and 1% of the registers).
maybe_snapshot :-
    current_prolog_flag(trace_db_snapshot_registers, Min),
    trace_db_size(Size),
    flag(trace_db_lines, Lines, Lines),
    (   snapshot_covers(_, Covered)
    ->  true
    ;   Covered = 0
    ),
    (   Size >= Min,
        Lines - Covered >= max(Min // 10, Size // 100),
        Lines > Covered
    ->  write_snapshot
    ;   true
    ).

snapshot_version(2).

write_snapshot :-
    opened(Dir, Journal, _),
    journal_out(Out, _),
    flush_output(Out),
    size_file(Journal, Bytes),
    flag(trace_db_lines, Lines, Lines),
    journal_tail(Journal, Bytes, Tail),
    journal_created(Created),
    journal_key(Kinds),
    trace_db_size(Size),
    snapshot_version(Version),
    snapshot_name(Name),
    directory_file_path(Dir, Name, File),
    atom_concat(File, '.part', Part),
    setup_call_cleanup(
        open(Part, write, Stream, [type(binary)]),
        ( fast_write(Stream, snapshot(Version, Created, Kinds, Bytes, Lines, Tail, Size)),
          forall(rkey(Hash, KeyId, Key),
                 ( key_counts(KeyId, Counts),
                   key_offsets(KeyId, Offsets),
                   fast_write(Stream, k(Hash, KeyId, Key, Counts, Offsets))
                 )),
          forall(distinct_trace(Trace),
                 ( trace_pairs(Trace, Pairs),
                   fast_write(Stream, t(Trace, Pairs))
                 )),
          fast_write(Stream, end)
        ),
        close(Stream)),
    rename_file(Part, File),
    retractall(snapshot_covers(_, _)),
    assertz(snapshot_covers(Bytes, Lines)).

distinct_trace(Trace) :-
    findall(T, ( trace_base(T, _) ; trace_added(T, _, _) ), Traces0),
    sort(Traces0, Traces),
    member(Trace, Traces).

%   The last (up to 256) bytes of the first Bytes bytes of Journal, as a string.
journal_tail(Journal, Bytes, Tail) :-
    Start is max(0, Bytes - 256),
    Length is Bytes - Start,
    setup_call_cleanup(open(Journal, read, In, [type(binary)]),
                       ( seek(In, Start, bof, _),
                         read_string(In, Length, Tail)
                       ),
                       close(In)).

%   load_snapshot(+Dir, +Journal, +Created, +Kinds, -Bytes, -Lines) is semidet: the
%   snapshot beside Journal is the index of its first Bytes bytes (Lines lines), and is
%   now loaded; fails (loading nothing) if there is none or it belongs to another journal.
load_snapshot(Dir, Journal, Created, Kinds, Bytes, Lines) :-
    snapshot_name(Name),
    directory_file_path(Dir, Name, File),
    exists_file(File),
    snapshot_version(Version),
    catch(setup_call_cleanup(
              open(File, read, In, [type(binary)]),
              ( fast_read(In, Header),
                Header = snapshot(Version, Created, Kinds, Bytes, Lines, Tail, Size),
                size_file(Journal, JournalBytes),
                JournalBytes >= Bytes,
                journal_tail(Journal, Bytes, Tail),
                flag(trace_db_ids, Base, Base),
                load_snapshot_items(In, Base, Base, MaxId),
                flag(trace_db_ids, _, MaxId + 1),
                flag(trace_db_size, _, Size),
                flag(trace_db_lines, _, Lines)
              ),
              close(In)),
          _,
          fail),
    !.
load_snapshot(_, _, _, _, _, _) :-
    clear_loaded_index,
    fail.

clear_loaded_index :-
    retractall(rkey(_, _, _)),
    retractall(key_counts(_, _)),
    retractall(key_base(_, _)),
    retractall(rshape(_, _, _, _, _)),
    retractall(context_shape(_, _)),
    retractall(shape_base(_, _)),
    retractall(trace_base(_, _)),
    flag(trace_db_size, _, 0),
    flag(trace_db_lines, _, 0),
    shapes_changed(reset).

%   Snapshot ids are shifted by Base, so that they stay unique in this process.
load_snapshot_items(In, Base, Max0, Max) :-
    fast_read(In, Item),
    (   Item == end
    ->  Max = Max0
    ;   snapshot_item(Item, Base, Id),
        Max1 is max(Max0, Id),
        load_snapshot_items(In, Base, Max1, Max)
    ).

snapshot_item(k(Hash, KeyId0, Key, Counts, Offsets), Base, KeyId) :-
    KeyId is Base + KeyId0,
    assertz(rkey(Hash, KeyId, Key)),
    assertz(key_counts(KeyId, Counts)),
    assertz(key_base(KeyId, Offsets)).
snapshot_item(t(Trace, Pairs), Base, Base) :-
    assertz(trace_base(Trace, Pairs)).

                 /*******************************
                 *      JOURNAL RECOVERY        *
                 *******************************/

%!  cut_partial_line(+Journal, +Kinds, -Recovery) is det.
%
%   If Journal does not end in a newline, its last line was either cut short by a crash or
%   written whole with its newline lost.  A last line that reads as one complete journal
%   entry (the rules of journal_term_problem/4) is kept and given its newline; any other is removed.
%   Recovery is `none`, `newline(Line)` (line Line kept, its newline added) or `cut(Bytes)`
%   (a torn last line of Bytes bytes removed); each but `none` is reported as a warning.

cut_partial_line(Journal, Kinds, Recovery) :-
    (   exists_file(Journal),
        size_file(Journal, Size),
        Size > 0,
        \+ last_byte_is_newline(Journal, Size)
    ->  last_newline_end(Journal, Size, Keep),
        (   complete_last_line(Journal, Kinds, Keep, Line)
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

%   complete_last_line(+Journal, +Kinds, +Start, -Line) is semidet: the bytes from Start
%   to the end of Journal (its last line, line number Line) read as one journal entry
%   (registers keyed on Kinds) and nothing more.
complete_last_line(Journal, Kinds, Start, Line) :-
    catch(setup_call_cleanup(open(Journal, read, In, [encoding(utf8)]),
                             ( seek(In, Start, bof, _),
                               read_term(In, Term, [module(db), syntax_errors(error)]),
                               read_term(In, Rest, [syntax_errors(error)])
                             ),
                             close(In)),
          _, fail),
    Term \== end_of_file,
    Rest == end_of_file,
    line_of_offset(Journal, Start, Line),
    line_position(Line, Position),
    \+ journal_term_problem(Position, Kinds, Term, _).

line_position(1, first) :-
    !.
line_position(2, second) :-
    !.
line_position(_, later).

append_newline(File) :-
    setup_call_cleanup(open(File, append, Out, [type(binary)]),
                       put_byte(Out, 0'\n),
                       close(Out)).

%   Line is the number of the line that starts at byte Offset of File (read in blocks:
%   the journal of a large DB has hundreds of megabytes).
line_of_offset(File, Offset, Line) :-
    setup_call_cleanup(open(File, read, In, [encoding(octet)]),
                       ( skip_bytes(In, Offset),
                         line_count(In, Line)
                       ),
                       close(In)).

skip_bytes(_, 0) :-
    !.
skip_bytes(In, Left) :-
    Block is min(Left, 1048576),
    read_string(In, Block, _),
    Left1 is Left - Block,
    skip_bytes(In, Left1).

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

                 /*******************************
                 *        CHECKING ENTRIES      *
                 *******************************/

%   read_journal_term(+In, +Journal, +Origin, -Term, -Line): the next term of the journal
%   and its line, Origin plus the stream's line count.
read_journal_term(In, Journal, Term, Line) :-
    read_journal_term(In, Journal, 0, Term, Line).

read_journal_term(In, Journal, Origin, Term, Line) :-
    catch(read_term(In, Term, [module(db), term_position(Pos), syntax_errors(error)]),
          error(syntax_error(What), Context),
          syntax_problem(Journal, Origin, What, Context)),
    (   Term == end_of_file
    ->  line_count(In, Line0)
    ;   stream_position_data(line_count, Pos, Line0)
    ),
    Line is Origin + Line0.

syntax_problem(Journal, Origin, What, Context) :-
    (   (   Context = file(_, Line0, _, _)
        ;   Context = stream(_, Line0, _, _)
        )
    ->  Line is Origin + Line0
    ;   Line = unknown
    ),
    throw(error(tsrrlca_db(corrupt_journal(Journal, Line, syntax_error(What))), _)).

%   journal_term_problem(+Position, +Kinds, +Term, -Reason) is semidet: Term is bad, for
%   Reason; a register's key must be its r-state's key on Kinds.
journal_term_problem(first, _, created(Time), not_a_number(Time)) :-
    !,
    \+ number(Time).
journal_term_problem(second, _, key_elements(Kinds), not_a_key(Kinds)) :-
    !,
    \+ ( is_list(Kinds),
         maplist(atom, Kinds)
       ).
journal_term_problem(_, Kinds, assert(Register), Reason) :-
    !,
    register_problem(Kinds, Register, Reason).
journal_term_problem(_, _, retract(Register), not_a_register(Register)) :-
    !,
    \+ register_shape(Register).
journal_term_problem(_, _, retractall(Register, Count), not_a_retraction) :-
    !,
    \+ ( register_shape(Register),
         integer(Count)
       ).
journal_term_problem(_, _, Term, unexpected_term(Term)).

register_shape(register(_, _, _, _, _, _)).

register_problem(_, Register, not_a_register(Register)) :-
    \+ register_shape(Register),
    !.
register_problem(Kinds, register(Hash, Key, RState, RAction, Trace, Frame), Reason) :-
    (   \+ ground(register(Hash, Key, RState, RAction, Trace, Frame))
    ->  Reason = not_ground
    ;   \+ ( integer(Hash), atom(Trace), integer(Frame), Frame >= 0 )
    ->  Reason = bad_types
    ;   \+ catch(rstate_key(Kinds, RState, Key), _, fail)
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
db_error(key_mismatch(Dir, Stored, Given)) -->
    [ 'trace DB ~w: its r-state keys are made of ~q, but it was opened to '-[Dir, Stored],
      'key on ~q; rebuild the DB (tsrrlca clone) or open it with its own key '-[Given],
      '(trace_db_open(Dir, ~q, _); in a session, set_setting(rstate:key_elements, ~q))'-
      [Stored, Stored]
    ].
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
journal_reason(changed_while_open) -->
    !,
    [ 'the register indexed here is no longer there (the journal was changed by ',
      'another program while the DB was open, or its snapshot is not its own: ',
      'remove trace_db.snapshot and open it again)'
    ].
journal_reason(not_a_key(Kinds)) -->
    !,
    [ 'key_elements/1 holds ~q, not a list of key element specifications'-[Kinds] ].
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
