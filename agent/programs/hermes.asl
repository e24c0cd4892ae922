/* Hermes: the mail robot's agent (AgentSpeak, Jason dialect).
 *
 * Subsumption layers, highest first, in the seed paper's pattern: one reactive plan per layer
 * at the top, guarded by `.intend` checks of its own and the higher layers' goals, dropping
 * every other intention when it takes over; the layers' goal plans below.
 *   1. state update        trips and the stored navigation instruction
 *   2. requesting trips    the `requestingTrip` mutex around the asynchronous `request_trip`
 *   3. collision handling  back up, turn left, drive on past the obstacle
 *   4. docking, undocking  `dock` at the destination; `undock` and turn round when a leg
 *                          starts at a dock
 *   5. intersections       forward, l_turn, r_turn, u_turn; an intersection seen before its
 *                          beacon's instruction came waits for it, and is never a silent turn
 *   6. wall following      the right-hand wall at the setpoint; a dead end's centre line when
 *                          bound for its dock
 *
 * Every parameter (speeds, setpoint, aim angles, distances) is a belief given by the robot
 * client from robot_client/robot.toml, the one file simulated and real robots share.
 *
 * Percepts: facingWall(D, WA), intersection(F, L, U), corridor(O, A), dockVisible, docked,
 * bumperPressed, navigationInstruction(I), destinationAhead (the next node is the leg's end). Actions: cmd_vel/6, disable_safety, dock, undock
 * and request_trip (asynchronous: its answer is navigationInstruction(start | none | wait), wait:
 * the next leg's dock is held by another robot, so the robot stays docked and asks again).
 */

/* ---- rules ---- */
calculateWallDistanceError(E) :- speed(S) & wallFollowAimAngle(A) & actionExecutionDuration(T)
    & E = S * math.sin(A * math.pi / 180) * T.
tooFarFromWall(D) :- wallFollowDistanceSetpoint(SP) & calculateWallDistanceError(E) & D > SP + E.
tooCloseToWall(D) :- wallFollowDistanceSetpoint(SP) & calculateWallDistanceError(E) & D < SP - E.
aboutToDoBigTurn(A) :- angleChangeTolerance(T) & math.abs(A) > T.
convertToRadian(A, R) :- R = A * math.pi / 180.
periodsToDrive(Distance, N) :- speed(S) & actionExecutionDuration(T)
    & N = math.ceil(math.max(Distance, 0) / S / T).
periodsPerSecond(N) :- actionExecutionDuration(T) & N = math.ceil(1 / T).

!requestTrip.

/* ==== layer activation: one reactive plan per layer, highest first ==== */

/* 1. state update */
-hasTrip <- !requestTrip.
+navigationInstruction(none) <- -requestingTrip; !requestTrip.
/* The next leg's dock is held by another robot: stay docked here, clear of the tunnels, and
 * ask again (the client sends the request after the server's retry delay). */
+navigationInstruction(wait) <- -requestingTrip; !requestTrip.
+navigationInstruction(start) : docked <- -requestingTrip; +hasTrip; disable_safety; !leaveDock.
+navigationInstruction(start) <- -requestingTrip; +hasTrip; disable_safety.
+navigationInstruction(N) : hasTrip <- -+navigation(N).

/* 3. collision handling (again, each period the bumper is still pressed after a recovery) */
+bumperPressed : hasTrip & not .intend(handleCollision)
    <- .drop_all_intentions;
       !handleCollision.
+facingWall(_, _) : hasTrip & bumperPressed & not .intend(handleCollision)
        & not .intend(handleDocking) & not .intend(leaveDock)
    <- .drop_all_intentions;
       !handleCollision.

/* 4. docking */
+dockVisible : hasTrip & navigation(dock) & not .intend(handleDocking)
        & not .intend(handleCollision)
    <- .drop_all_intentions;
       !handleDocking.

/* 5. intersection handling */
+intersection(F, L, U) : hasTrip & not crossing(_) & navigation(N) & N \== dock
        & facingWall(_, WA)
        & not .intend(handleIntersection(_, _, _, _)) & not .intend(awaitInstruction(_, _, _, _, _))
        & not .intend(leaveDock) & not .intend(handleDocking) & not .intend(handleCollision)
    <- .drop_all_intentions;
       !handleIntersection(F, L, U, WA).
+intersection(F, L, U) : hasTrip & not crossing(_) & not navigation(_) & facingWall(_, WA)
        & instructionWaitPeriods(K)
        & not .intend(handleIntersection(_, _, _, _)) & not .intend(awaitInstruction(_, _, _, _, _))
        & not .intend(leaveDock) & not .intend(handleDocking) & not .intend(handleCollision)
    <- .drop_all_intentions;
       !awaitInstruction(F, L, U, WA, K).

/* 6. wall following */
+facingWall(D, WA) : hasTrip & not .intend(wallFollow(_, _))
        & not .intend(handleIntersection(_, _, _, _)) & not .intend(awaitInstruction(_, _, _, _, _))
        & not .intend(leaveDock) & not .intend(handleDocking) & not .intend(handleCollision)
    <- !clearCrossing;
       !wallFollow(D, WA).

/* ==== 2. requesting trips ==== */
+!requestTrip : not hasTrip & not requestingTrip <- +requestingTrip; request_trip.
+!requestTrip <- true.

/* ==== 3. collision handling: back up, turn left while moving on, drive on ==== */
+!handleCollision : backupDistance(B) & periodsToDrive(B, N) & recoveryTurnAngle(A)
        & periodsPerSecond(P)
    <- !performRepeatedBackwards(N);
       !freeUp;
       !performRepeatedTurns(A, P);
       !passBy.

/* Drive on a little before the wall takes over again, so that an obstacle is passed, not
 * met again at once. */
+!passBy : recoveryForwardDistance(D) & periodsToDrive(D, N) <- !performRepeatedForwards(N).

/* Still pressed after backing up: wedged (something behind as well); only turning on the
 * spot frees it. */
+!freeUp : bumperPressed & wedgedSpinAngle(A) & periodsPerSecond(P) & convertToRadian(A, R)
    <- !performRepeatedSpins(R, P).
+!freeUp <- true.

/* ==== 4. docking and undocking ==== */
+!handleDocking <- dock; -navigation(dock); -hasTrip.
/* A failed dock (blocked, or the field lost): back off; the wall leads the robot back into
 * the dock's field, and the next sighting tries again. */
-!handleDocking : backupDistance(B) & periodsToDrive(B, N)
    <- .print("docking failed: backing off to try again");
       !performRepeatedBackwards(N).

/* A leg that starts at a dock: back out, then turn round as the start beacon's instruction
 * says (the server answers u_turn there); without one, a dead end is left the same way. */
+!leaveDock : instructionWaitPeriods(K) <- undock; !turnRound(K).
-!leaveDock : instructionWaitPeriods(K)
    <- .print("undocking was cut short: turning round from here");
       !turnRound(K).
+!turnRound(K) : navigation(u_turn) <- -navigation(u_turn); !spinRound.
+!turnRound(K) : navigation(N) & N \== dock
    <- .print("leaving a dock with instruction ", N, ": a dead end is left by turning round");
       -navigation(N);
       !spinRound.
+!turnRound(K) : K > 0 <- cmd_vel(0, 0, 0, 0, 0, 0); !turnRound(K - 1).
+!turnRound(K) <- .print("no instruction at the start beacon: turning round"); !spinRound.
+!spinRound : undockTurnAngle(A) & periodsPerSecond(P) & convertToRadian(A / 2, R)
    <- !performRepeatedSpins(R, 2 * P).

/* ==== 5. intersection handling ==== */
+!handleIntersection(F, L, U, WA) : navigation(forward) & crossingMaxDistance(C)
        & crossingMargin(M) & periodsToDrive(math.min(F - M, C), N) & periodsPerSecond(P)
    <- !performRepeatedTurns(-1 * WA, P);
       !performRepeatedForwards(N);
       !crossed(forward).
+!handleIntersection(F, L, U, WA) : navigation(l_turn) & lTurnAimAngle(LA) & crossingMargin(M)
        & periodsToDrive(L - M, N) & periodsPerSecond(P)
    <- !performRepeatedTurns(LA - WA, P);
       !performRepeatedForwards(N);
       !crossed(l_turn).
/* A right turn is explicit, but its manoeuvre is the wall's: following the right-hand wall
 * carries the robot round the corner into the right-hand tunnel. */
+!handleIntersection(F, L, U, WA) : navigation(r_turn) <- !crossed(r_turn).
/* A U-turn turns on the spot, over two seconds: turning 120 degrees in one second while
 * driving asks more of the wheels than the Create 3 has (it would turn some 80 degrees and
 * head into the branch on the left). */
+!handleIntersection(F, L, U, WA) : navigation(u_turn) & uTurnAimAngle(UA) & crossingMargin(M)
        & periodsToDrive(U - M, N) & periodsPerSecond(P) & convertToRadian((UA - WA) / 2, R)
    <- !performRepeatedSpins(R, 2 * P);
       !performRepeatedForwards(N);
       !crossed(u_turn).
+!handleIntersection(_, _, _, _) <- true.

/* The note goes only once the manoeuvre is done (a bump mid-turn keeps it); the intersection
 * is then left behind before another one counts. */
+!crossed(N) : crossingClearPeriods(K) <- -navigation(N); -+crossing(K).

/* An intersection seen before its beacon's instruction: stop and wait for it; if none comes,
 * follow the wall and say so (the next beacon re-plans the route from wherever it leads). */
+!awaitInstruction(F, L, U, WA, K) : navigation(N) & N \== dock
    <- !handleIntersection(F, L, U, WA).
+!awaitInstruction(F, L, U, WA, K) : K > 0
    <- cmd_vel(0, 0, 0, 0, 0, 0);
       !awaitInstruction(F, L, U, WA, K - 1).
+!awaitInstruction(F, L, U, WA, K) : crossingClearPeriods(C)
    <- .print("no instruction came for this intersection: following the wall");
       -+crossing(C).

+!clearCrossing : crossing(_) & intersection(_, _, _) & crossingClearPeriods(C) <- -+crossing(C).
+!clearCrossing : crossing(K) & K > 1 <- -+crossing(K - 1).
+!clearCrossing : crossing(_) <- -crossing(_).
+!clearCrossing <- true.

/* ==== 6. wall following ==== */
+!wallFollow(D, WA) : destinationAhead & not crossing(_) & not navigation(_) & corridor(O, A)
    <- !centreFollow(O, A).
+!wallFollow(D, WA) : navigation(dock) & corridor(O, A) <- !centreFollow(O, A).
+!wallFollow(D, WA) : tooFarFromWall(D) & wallFollowAimAngle(AA) <- !turn(-1 * AA + WA).
+!wallFollow(D, WA) : tooCloseToWall(D) & wallFollowAimAngle(AA) <- !turn(AA + WA).
+!wallFollow(D, WA) <- !turn(WA).

/* Bound for the dock (the tunnel ahead ends at it): the dead end's centre line, where the
 * dock's IR field is. O > 0: right
 * of the centre line. */
+!centreFollow(O, A) : dockCentreTolerance(E) & O > E & wallFollowAimAngle(AA) <- !turn(AA + A).
+!centreFollow(O, A) : dockCentreTolerance(E) & O < -E & wallFollowAimAngle(AA)
    <- !turn(-1 * AA + A).
+!centreFollow(O, A) <- !turn(A).

/* ==== movement primitives: one cmd_vel per period ==== */
+!turn(A) : aboutToDoBigTurn(A) & speed(S) & convertToRadian(A, R) <- cmd_vel(S / 2, 0, 0, 0, 0, R).
+!turn(A) : speed(S) & convertToRadian(A, R) <- cmd_vel(S, 0, 0, 0, 0, R).

+!performRepeatedTurns(A, N) : N > 1 <- !turn(A); !performRepeatedTurns(A, N - 1).
+!performRepeatedTurns(A, N) : N == 1 <- !turn(A).
+!performRepeatedTurns(A, N) <- true.

+!performRepeatedForwards(N) : N > 1 & speed(S) <- cmd_vel(S, 0, 0, 0, 0, 0); !performRepeatedForwards(N - 1).
+!performRepeatedForwards(N) : N == 1 & speed(S) <- cmd_vel(S, 0, 0, 0, 0, 0).
+!performRepeatedForwards(N) <- true.

+!performRepeatedBackwards(N) : N > 1 & speed(S) <- cmd_vel(-S, 0, 0, 0, 0, 0); !performRepeatedBackwards(N - 1).
+!performRepeatedBackwards(N) : N == 1 & speed(S) <- cmd_vel(-S, 0, 0, 0, 0, 0).
+!performRepeatedBackwards(N) <- true.

+!performRepeatedSpins(R, N) : N > 0 <- cmd_vel(0, 0, 0, 0, 0, R); !performRepeatedSpins(R, N - 1).
+!performRepeatedSpins(R, N) <- true.
